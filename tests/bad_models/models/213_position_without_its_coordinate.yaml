# expect: configuration constraint `constraint 1` does not depend on its dependent coordinate `a1`
# at: 8:33
bodies:
  - {name: a, mass: 1, inertia: [1, 2, 3]}
joints:
  - {name: j, kind: gimbal, parent: ground, child: a, coordinates: [a1, a2, a3]}
constraints:
  - {position: "a2", dependent: a1}
