description: >
  A flexible appendage bending in two planes: a rigid hub on a gimbal (body-fixed X-Y-Z
  angles a, b, c) at the origin carries, 10 cm out along its x axis, a clamped-free beam
  along x that deflects along y (two modes, u1 u2) and along z (two modes, u3 u4), with a
  different flexural rigidity in each plane and foreshortening. A rigid sensor head at the
  beam's tip follows the deformed tip (its position and both slopes) and turns about its
  own x axis (ph). A small thruster fixed to the deformed cross-section at 0.8 L pushes
  and twists it (a follower load, constant in the section frame). Gravity along -z.
parameters:
  mh: 4.0       # hub mass, kg
  zh: -0.05     # hub centre of mass below the pivot, m
  Jhx: 0.030    # hub central inertia about x, kg m^2
  Jhy: 0.025    # about y, kg m^2
  Jhz: 0.020    # about z, kg m^2
  r0: 0.1       # beam root offset along the hub's x axis, m
  L: 1.2        # beam length, m
  rho: 0.9      # beam mass per length, kg/m
  EIy: 60.0     # flexural rigidity of the bending along y (x-y plane), N m^2
  EIz: 25.0     # flexural rigidity of the bending along z (x-z plane), N m^2
  mt: 0.3       # sensor head mass, kg
  cx: 0.04      # sensor head centre of mass in its frame, m
  cy: 0.015     # m
  cz: -0.01     # m
  Jtx: 4.0e-4   # sensor head central inertia about x, kg m^2
  Jty: 6.0e-4   # about y, kg m^2
  Jtz: 7.0e-4   # about z, kg m^2
  Fx: -0.2      # thruster force in the section frame, N
  Fy: 0.5       # N
  Fz: 1.0       # N
  Tx: 0.02      # thruster torque in the section frame, N m
  Ty: -0.03     # N m
  Tz: 0.05      # N m
  g: 9.81       # m/s^2
gravity: [0, 0, -g]
bodies:
  - name: hub
    mass: mh
    com: [0, 0, zh]
    inertia: [Jhx, Jhy, Jhz]
  - name: beam
    beam:
      length: L
      mass_per_length: rho
      EI: [EIy, EIz]
      axis: x
      deflection: [y, z]
      modes: [2, 2]
      shapes: clamped_free
  - name: head
    mass: mt
    com: [cx, cy, cz]
    inertia: [Jtx, Jty, Jtz]
joints:
  - {name: pivot, kind: gimbal, parent: ground, child: hub, coordinates: [a, b, c]}
  - {name: root, kind: fixed, parent: hub, child: beam, origin: [r0, 0, 0]}
  - {name: wrist, kind: revolute, parent: beam, child: head, at: L, axis: x, coordinate: ph}
forces:
  - body: beam
    at: 0.8*L
    frame: section
    force: [Fx, Fy, Fz]
    torque: [Tx, Ty, Tz]
points:
  - {name: tip, body: beam, at: L}
  - {name: thruster, body: beam, at: 0.8*L}
  - {name: head, body: head, at: [cx, cy, cz]}
