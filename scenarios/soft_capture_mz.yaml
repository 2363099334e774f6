description: >
  System B single-direction collision (paper section 5): 50 N m about the end frame's z for 0.01 s, then free motion to 60 s; damping 1# (c = 1.0).
model: soft_capture_2joint
parameters:
  c: 1.0
events:
  - {at: 0, duration: 0.01, load: {Mz: 50}}
duration: 60
output_step: 0.01
integrator: {method: rk4, step: 0.01}
outputs: [x0, y0, z0, a0, b0, c0, ax1, ay1, az1, sz1, ax2, ay2, az2, sz2, x0_d, y0_d, z0_d, a0_d, b0_d, c0_d, energy]
summary:
  - {name: x0_d_settling, output: x0_d, settling: 0.001, from: 0.01}
  - {name: y0_d_settling, output: y0_d, settling: 0.001, from: 0.01}
  - {name: z0_d_settling, output: z0_d, settling: 0.001, from: 0.01}
  - {name: a0_d_settling, output: a0_d, settling: 0.001, from: 0.01}
  - {name: b0_d_settling, output: b0_d, settling: 0.001, from: 0.01}
  - {name: c0_d_settling, output: c0_d, settling: 0.001, from: 0.01}
plot: [az1, az2, c0]
