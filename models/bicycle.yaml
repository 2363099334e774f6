description: >
  The Whipple bicycle with the benchmark parameters of Meijaard, Papadopoulos, Ruina and
  Schwab (Proc. R. Soc. A 463 (2007) 1955): rear wheel R, rear frame B (with the rider),
  front frame H (fork and handlebar) steered about an axis tilted back by lam, front
  wheel F; knife-edge wheels rolling without slipping on the ground. Ground axes x
  forward, y left, z up (the paper's y right, z down: its products of inertia change
  sign, its steer angle too). Coordinates: the rear contact x, y, the yaw psi, the lean
  phi, the rear frame's pitch theta (set by the front wheel touching the ground), the
  rear wheel's rotation thR, the steer delta and the front wheel's rotation thF.
  Independent speeds: phi', delta', thR' (the forward speed v = rR thR').
parameters:
  w: 1.02        # wheelbase, m
  c: 0.08        # trail, m
  lam: pi/10     # steer axis tilt, rad
  g: 9.81
  rR: 0.3
  mR: 2
  IRxx: 0.0603
  IRyy: 0.12
  xB: 0.3
  zB: -0.9       # the paper's z (down)
  mB: 85
  IBxx: 9.2
  IByy: 11
  IBzz: 2.8
  IBxz: 2.4      # the paper's (z down)
  xH: 0.9
  zH: -0.7
  mH: 4
  IHxx: 0.05892
  IHyy: 0.06
  IHzz: 0.00708
  IHxz: -0.00756
  rF: 0.35
  mF: 3
  IFxx: 0.1405
  IFyy: 0.28
gravity: [0, 0, -g]
bodies:
  - name: rear_frame
    mass: mB
    com: [xB, 0, -zB - rR]
    inertia: [[IBxx, 0, -IBxz], [0, IByy, 0], [-IBxz, 0, IBzz]]
  - {name: rear_wheel, mass: mR, inertia: [IRxx, IRyy, IRxx]}
  - name: front_frame
    mass: mH
    com: [xH - w - c, 0, -zH]
    inertia: [[IHxx, 0, -IHxz], [0, IHyy, 0], [-IHxz, 0, IHzz]]
  - {name: front_wheel, mass: mF, inertia: [IFxx, IFyy, IFxx]}
joints:
  - name: rear_contact
    kind: custom
    parent: ground
    child: rear_frame
    motions:
      - translate: {axis: x, coordinate: x}
      - translate: {axis: y, coordinate: y}
      - rotate: {axis: z, coordinate: psi}
      - rotate: {axis: x, coordinate: phi}
      - translate: {axis: z, distance: rR}
      - rotate: {axis: y, coordinate: theta}
  - {name: rear_hub, kind: revolute, parent: rear_frame, child: rear_wheel, axis: y, coordinate: thR}
  - name: steer
    kind: custom
    parent: rear_frame
    child: front_frame
    origin: [w + c, 0, -rR]
    motions:
      - rotate: {axis: y, angle: -lam}
      - rotate: {axis: z, coordinate: delta}
      - rotate: {axis: y, angle: lam}
  - {name: front_hub, kind: revolute, parent: front_frame, child: front_wheel, origin: [-c, 0, rF], axis: y, coordinate: thF}
constraints:
  - rolling: {body: rear_wheel, radius: rR, axis: y}
    dependent: [x, y]
  - rolling: {body: front_wheel, radius: rF, axis: y, touch: theta}
    dependent: [thF, psi]
points:
  - {name: rear_contact, body: rear_frame, at: [0, 0, -rR]}
  - {name: front_hub, body: front_wheel, at: [0, 0, 0]}
