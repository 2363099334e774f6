# expect: YAML tags are not supported (`!!null`): write the value without it
# at: 3:21
description: !!null x
bodies:
  - {name: a, mass: 1, inertia: [1, 1, 1]}
joints:
  - {name: j, kind: revolute, parent: ground, child: a, axis: z, coordinate: q}
