# expect: `1e99999` is too large for double precision
# at: 3:17
parameters: {m: 1e99999}
bodies:
  - {name: a, mass: 1, inertia: [1, 1, 1]}
joints:
  - {name: j, kind: revolute, parent: ground, child: a, axis: z, coordinate: q}
