# expect: field `velocity` does not apply to a `gimbal` joint
# at: 6:55
bodies:
  - {name: a, mass: 1, inertia: [1, 2, 3]}
joints:
  - {name: j, kind: gimbal, parent: ground, child: a, velocity: body, coordinates: [a1, a2, a3]}
