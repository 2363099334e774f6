# expect: YAML tags are not supported (`!!binary`): write the value without it
# at: 3:23
description: !!binary aGVsbG8=
bodies:
  - {name: a, mass: 1, inertia: [1, 1, 1]}
joints:
  - {name: j, kind: revolute, parent: ground, child: a, axis: z, coordinate: q}
