# expect: a constraint is either an `equation` of the speeds or a `position` of the coordinates, not both
# at: 8:49
bodies:
  - {name: a, mass: 1, inertia: [1, 2, 3]}
joints:
  - {name: j, kind: gimbal, parent: ground, child: a, coordinates: [a1, a2, a3]}
constraints:
  - {equation: "a1_d", dependent: a1, position: "a1"}
