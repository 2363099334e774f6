# expect: a quaternion's speeds are the body angular velocities, not its rates
# at: 6:61
bodies:
  - {name: a, mass: 1, inertia: [1, 2, 3]}
joints:
  - {name: j, kind: free, parent: ground, child: a, speeds: rates, parametrization: quaternion, coordinates: [x, y, z, e0, e1, e2, e3]}
