# expect: `bodies[1].beam.torsion` is missing the field `GJ`
# at: 5:63
bodies:
  - {name: hub, mass: 1, inertia: [1, 1, 1]}
  - {name: arm, beam: {length: 1, mass: 0.5, EI: 10, torsion: {modes: 2, polar_inertia: 0.01}}}
joints:
  - {name: hub_joint, kind: revolute, parent: ground, child: hub, coordinate: th}
  - {name: root, kind: fixed, parent: hub, child: arm}
