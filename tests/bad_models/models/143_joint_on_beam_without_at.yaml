# expect: hangs on the beam `arm` but does not say where
# at: 9:43
parameters: {L: 2.0}
bodies:
  - {name: arm, beam: {length: L, mass_per_length: 0.5, EI: 10, modes: 2}}
  - {name: tip, mass: 0.1, inertia: [0.01, 0.01, 0.01]}
joints:
  - {name: hub, kind: revolute, parent: ground, child: arm, coordinate: th}
  - {name: wrist, kind: revolute, parent: arm, child: tip, coordinate: ph}
