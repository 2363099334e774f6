# expect: `parametrization` is `euler` or `quaternion`, found `quat`
# at: 6:70
bodies:
  - {name: a, mass: 1, inertia: [1, 2, 3]}
joints:
  - {name: j, kind: free, parent: ground, child: a, parametrization: quat, coordinates: [x, y, z, a1, a2, a3]}
