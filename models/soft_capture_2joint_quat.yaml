description: >
  System B (Energies 13 (2020) 1530) with a quaternion base: soft_capture_2joint with the
  free-floating base's attitude as a unit quaternion (e0, e1, e2, e3), its speeds the
  base's angular velocity in its own frame (wx0, wy0, wz0), so that no orientation is
  singular. Same bodies, joints, loads and parameters; the base position's speeds stay
  the rates of x0, y0, z0. Coordinates x0, y0, z0, e1, e2, e3, the joints', then e0.
parameters:
  k_rot: 40     # N m/rad, every rotational DOF
  k_lin: 40     # N/m, every translational DOF
  c: 1.0        # N s/m or N m s/rad, every DOF ("damping 1#")
  m0: 200       # base mass, kg
  I0x: 53.3     # base central inertia, kg m^2
  I0y: 53.3
  I0z: 66.7
  ms: 8         # segment mass, kg
  Isx: 5        # segment central inertia, kg m^2
  Isy: 5
  Isz: 2.5
  L: 1.0        # segment length, m
  d1: 0.5       # joint 1 offset on the base along its z axis, m
inputs: [Fx, Fy, Fz, Mx, My, Mz]
bodies:
  - name: base
    mass: m0
    inertia: [I0x, I0y, I0z]
  - name: seg1
    mass: ms
    com: [0, 0, L/2]
    inertia: [Isx, Isy, Isz]
  - name: seg2
    mass: ms
    com: [0, 0, L/2]
    inertia: [Isx, Isy, Isz]
joints:
  - name: float
    kind: free
    parent: ground
    child: base
    parametrization: quaternion
    speeds: [wx0, wy0, wz0]
    coordinates: [x0, y0, z0, e0, e1, e2, e3]
  - name: joint1
    kind: compliant
    parent: base
    child: seg1
    origin: [0, 0, d1]
    coordinates: {ax: ax1, ay: ay1, az: az1, sz: sz1}
    spring: {rotation: k_rot, translation: k_lin}
    damper: c
  - name: joint2
    kind: compliant
    parent: seg1
    child: seg2
    origin: [0, 0, L]
    coordinates: {ax: ax2, ay: ay2, az: az2, sz: sz2}
    spring: {rotation: k_rot, translation: k_lin}
    damper: c
forces:
  # Load on the last segment: force at its end point, both in its own frame.
  - body: seg2
    at: [0, 0, L]
    frame: seg2
    force: [Fx, Fy, Fz]
    torque: [Mx, My, Mz]
points:
  - name: end
    body: seg2
    at: [0, 0, L]
