# expect: constraint `constraint 1` is not linear in the speeds: `a1_d*a2_d`
# at: 8:16
bodies:
  - {name: a, mass: 1, inertia: [1, 2, 3]}
joints:
  - {name: j, kind: gimbal, parent: ground, child: a, coordinates: [a1, a2, a3]}
constraints:
  - {equation: "a1_d*a2_d", dependent: a1}
