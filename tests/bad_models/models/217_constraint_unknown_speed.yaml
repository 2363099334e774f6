# expect: `w` is not a speed of the model
# at: 8:35
bodies:
  - {name: a, mass: 1, inertia: [1, 2, 3]}
joints:
  - {name: j, kind: gimbal, parent: ground, child: a, coordinates: [a1, a2, a3]}
constraints:
  - {equation: "a1_d", dependent: w}
