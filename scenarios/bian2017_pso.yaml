description: >
  The paper's absorber optimization (section 6.1): the impact study of
  bian2017_impact_absorber searched by particle swarm over the absorber's mass m, offset
  sa, damping c and position r within the paper's bounds, minimizing the time after the
  impact until the tip deflection u1 stays below 0.01 m. For every candidate the spring k
  is tuned anew for 1:2 internal resonance (the spec's System A). Run it with
  `kanegen optimize bian2017_pso`.
model: bian2017
tune: {parameter: k, ratio: "1:2"}
driven:
  q1: 0.15*sin(sqrt(2)*t/5)
  q2: 0.2*cos(pi*t/7)
events:
  - at: 10
    impulse: {point: tip, frame: link2, direction: [0, 1, 0], magnitude: 0.1*0.4}
duration: 80
output_step: 0.01
integrator: {method: dopri5, rtol: 1e-8, atol: 1e-11}
outputs: [u1, s]
summary:
  - {name: peak_u1, output: u1, peak: true, from: 10}
  - {name: settling_0.01m, output: u1, settling: 0.01, from: 10}
plot: [u1, s]
optimize:
  parameters:
    m: [0.05, 0.2]
    sa: [0.05, 0.1]
    c: [0.001, 0.02]
    r: [0.1, 0.9]
  objective: settling_0.01m
  swarm: 20
  iterations: 30
  seed: 1
