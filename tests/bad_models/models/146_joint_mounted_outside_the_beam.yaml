# expect: position 2.5 is outside the beam (0 to 2 at the default parameters)
# at: 9:80
parameters: {L: 2.0}
bodies:
  - {name: arm, beam: {length: L, mass_per_length: 0.5, EI: 10, modes: 2}}
  - {name: tip, mass: 0.1, inertia: [0.01, 0.01, 0.01]}
joints:
  - {name: hub, kind: revolute, parent: ground, child: arm, coordinate: th}
  - {name: wrist, kind: revolute, parent: arm, child: tip, coordinate: ph, at: L + 0.5}
