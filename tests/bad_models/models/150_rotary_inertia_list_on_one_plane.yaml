# expect: `rotary_inertia` is one formula, or a list of two for a beam bending in two planes
# at: 5:80
bodies:
  - {name: hub, mass: 1, inertia: [1, 1, 1]}
  - {name: arm, beam: {length: 1, mass: 0.5, EI: 10, modes: 2, rotary_inertia: [0.01, 0.02]}}
joints:
  - {name: hub_joint, kind: revolute, parent: ground, child: hub, coordinate: th}
  - {name: root, kind: fixed, parent: hub, child: arm}
