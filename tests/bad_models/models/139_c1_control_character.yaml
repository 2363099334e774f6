# expect: the file contains a control character (U+0090), which YAML does not allow
# at: 3:15
description: ab
bodies:
  - {name: a, mass: 1, inertia: [1, 1, 1]}
joints:
  - {name: j, kind: revolute, parent: ground, child: a, axis: z, coordinate: q}
