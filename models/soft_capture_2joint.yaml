description: >
  System B reference instance (Energies 13 (2020) 1530): free-floating base with a chain of
  two compliant joints, each with X/Y/Z-angle and Z-line DOFs free (spring k, dashpot c on
  every coordinate), no gravity; load F at the last segment's end point and torque M, both
  in the last segment's frame.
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
    coordinates: [x0, y0, z0, a0, b0, c0]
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
