# expect: `at` applies to a joint on a beam; the parent `hub` of joint `arm_joint` is rigid
# at: 9:84
parameters: {L: 2.0}
bodies:
  - {name: hub, mass: 1, inertia: [1, 1, 1]}
  - {name: arm, mass: 0.1, inertia: [0.01, 0.01, 0.01]}
joints:
  - {name: hub_joint, kind: revolute, parent: ground, child: hub, coordinate: th}
  - {name: arm_joint, kind: revolute, parent: hub, child: arm, coordinate: ph, at: L}
