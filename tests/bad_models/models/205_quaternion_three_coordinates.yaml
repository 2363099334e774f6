# expect: a `gimbal` joint has 4 coordinates, found 3
# at: 6:97
bodies:
  - {name: a, mass: 1, inertia: [1, 2, 3]}
joints:
  - {name: j, kind: gimbal, parent: ground, child: a, parametrization: quaternion, coordinates: [a1, a2, a3]}
