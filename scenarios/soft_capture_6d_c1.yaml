description: >
  System B six-dimensional collision, damping 1# (c = 1.0).
model: soft_capture_2joint
parameters:
  c: 1.0
events:
  - {at: 0, duration: 0.01, load: {Fx: 50, Fy: 50, Fz: 50, Mx: 50, My: 50, Mz: 50}}
duration: 60
output_step: 0.01
integrator: {method: rk4, step: 0.01}
outputs: [x0, y0, z0, a0, b0, c0, ax1, ay1, az1, sz1, ax2, ay2, az2, sz2, x0_d, y0_d, z0_d, a0_d, b0_d, c0_d, base.wx, base.wy, base.wz, end.x, end.y, end.z, energy]
summary:
  - {name: x0_d_steady, output: x0_d, steady: 0.001, from: 0.01}
  - {name: y0_d_steady, output: y0_d, steady: 0.001, from: 0.01}
  - {name: z0_d_steady, output: z0_d, steady: 0.001, from: 0.01}
  - {name: base_wx_steady, output: base.wx, steady: 0.001, from: 0.01}
  - {name: base_wy_steady, output: base.wy, steady: 0.001, from: 0.01}
  - {name: base_wz_steady, output: base.wz, steady: 0.001, from: 0.01}
plot: [x0_d, y0_d, z0_d, base.wx, base.wy, base.wz]
