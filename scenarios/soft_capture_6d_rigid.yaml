description: >
  System B six-dimensional collision, rigidity mode: every joint DOF locked (driven at 0); F = (50, 50, 50) N, M = (50, 50, 50) N m for 0.01 s.
model: soft_capture_2joint
parameters:
  c: 1.0
driven:   # rigidity mode: every joint DOF held at 0
  ax1: 0
  ay1: 0
  az1: 0
  sz1: 0
  ax2: 0
  ay2: 0
  az2: 0
  sz2: 0
events:
  - {at: 0, duration: 0.01, load: {Fx: 50, Fy: 50, Fz: 50, Mx: 50, My: 50, Mz: 50}}
duration: 60
output_step: 0.01
integrator: {method: rk4, step: 0.01}
outputs: [x0, y0, z0, a0, b0, c0, ax1, ay1, az1, sz1, ax2, ay2, az2, sz2, x0_d, y0_d, z0_d, a0_d, b0_d, c0_d, base.wx, base.wy, base.wz, effort.ax1, effort.ay1, effort.az1, effort.sz1, effort.ax2, effort.ay2, effort.az2, effort.sz2]
plot: [x0_d, y0_d, z0_d, base.wx, base.wy, base.wz]
