description: >
  System A impact study (paper section 6.1) with the paper's PSO optimum absorber
  (m = 0.074, sa = 0.060, c = 0.012, r = 0.797; k tuned 1:2 for these values); joints driven,
  a 0.04 N s impulse along link 2's y axis at the tip at t = 10 s (a 0.1 kg mass at
  0.4 m/s taken up by the arm).
model: bian2017
parameters:
  m: 0.074
  sa: 0.060
  c: 0.012
  r: 0.797
# k: the 1:2 internal resonance of the (u1, s) subsystem at these parameters (the spec's
# System A: the larger of the two values; joints locked, being without stiffness).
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
outputs: [u1, s, u1_d, s_d, tip.x, tip.y, effort.q1, effort.q2, energy]
summary:
  - {name: peak_u1, output: u1, peak: true, from: 10}
  - {name: decay_50_percent, output: u1, decay: 0.5, from: 10}
  - {name: decay_90_percent, output: u1, decay: 0.1, from: 10}
  - {name: settling_0.01m, output: u1, settling: 0.01, from: 10}
plot: [u1, s]
