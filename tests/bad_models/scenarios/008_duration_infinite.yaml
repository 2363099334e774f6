# expect: `1e400` is too large for double precision
model: double_pendulum
parameters: {m1: 1.5}
initial: {q1: 0.1, q2_d: 0.2}
inputs:
  tau1: -0.1*q1_d
events:
  - {at: 1, duration: 0.5, load: {tau2: 0.3}}
  - at: 2
    impulse: {point: tip, frame: link2, direction: [0, 1, 0], magnitude: 0.1}
duration: 1e400
output_step: 0.01
integrator: {method: dopri5, rtol: 1e-8, atol: 1e-11}
outputs: [q1, q2, q1_d, tip.x, tip.vy, energy]
summary:
  - {name: peak_q1, output: q1, peak: true, from: 2}
plot: [q1, q2]
