# expect: YAML tags are not supported (`!include`): write the value without it
# at: 5:15
parameters:
  m: 1
  l: !include other.yaml
bodies:
  - {name: a, mass: 1, inertia: [1, 1, 1]}
joints:
  - {name: j, kind: revolute, parent: ground, child: a, axis: z, coordinate: q}
