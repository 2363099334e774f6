description: >
  A planar two-link manipulator with both links flexible: a hub turning about z carries
  link 1 (a clamped-free beam, two modes); the elbow motor (a rigid body) is mounted on
  the tip of link 1 and follows its deflection and slope; it turns link 2 (two modes),
  which carries a payload at its tip. Horizontal plane, no gravity. Joint torques are the
  inputs.
parameters:
  L1: 1.0       # m
  L2: 0.8       # m
  rho1: 2.0     # kg/m
  rho2: 1.5     # kg/m
  EI1: 400      # N m^2
  EI2: 150      # N m^2
  Jh: 0.1       # kg m^2, hub
  me: 0.5       # kg, elbow motor
  Je: 0.002     # kg m^2, elbow motor
  mp: 0.3       # kg, payload
inputs: [tau1, tau2]
bodies:
  - {name: hub, mass: 1.0, inertia: [Jh, Jh, Jh]}
  - name: link1
    beam:
      length: L1
      mass_per_length: rho1
      EI: EI1
      modes: 2
      shapes: clamped_free
      coordinates: [u11, u12]
  - {name: elbow, mass: me, inertia: [Je, Je, Je]}
  - name: link2
    beam:
      length: L2
      mass_per_length: rho2
      EI: EI2
      modes: 2
      shapes: clamped_free
      coordinates: [u21, u22]
    point_masses:
      - {at: L2, mass: mp}
joints:
  - {name: shoulder, kind: revolute, parent: ground, child: hub, axis: z, coordinate: th1}
  - {name: root1, kind: fixed, parent: hub, child: link1}
  - {name: mount, kind: fixed, parent: link1, child: elbow, at: L1}
  - {name: elbow_joint, kind: revolute, parent: elbow, child: link2, axis: z, coordinate: th2}
forces:
  - {coordinate: th1, value: tau1}
  - {coordinate: th2, value: tau2}
points:
  - {name: elbow, body: elbow, at: [0, 0, 0]}
  - {name: tip, body: link2, at: L2}
