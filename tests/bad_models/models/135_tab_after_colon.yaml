# expect: a tab after `:`: YAML separates a key from its value with a space, not a tab
# at: 3:13
description:	x
bodies:
  - {name: a, mass: 1, inertia: [1, 1, 1]}
joints:
  - {name: j, kind: revolute, parent: ground, child: a, axis: z, coordinate: q}
