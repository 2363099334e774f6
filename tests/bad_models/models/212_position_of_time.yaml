# expect: configuration constraint `constraint 1` depends on speeds, inputs or time: `a1 - t`
# at: 8:16
bodies:
  - {name: a, mass: 1, inertia: [1, 2, 3]}
joints:
  - {name: j, kind: gimbal, parent: ground, child: a, coordinates: [a1, a2, a3]}
constraints:
  - {position: "a1 - t", dependent: a1}
