# expect: the constraints make every speed dependent: the model has no degree of freedom
# at: 8:3
bodies:
  - {name: a, mass: 1, inertia: [1, 2, 3]}
joints:
  - {name: j, kind: gimbal, parent: ground, child: a, coordinates: [a1, a2, a3]}
constraints:
  - {equation: "a1_d", dependent: a1}
  - {equation: "a2_d", dependent: a2}
  - {equation: "a3_d", dependent: a3}
