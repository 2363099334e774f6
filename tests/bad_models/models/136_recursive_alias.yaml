# expect: this alias is inside the value of its own anchor (a recursive alias)
# at: 3:8
x: &a [*a]
bodies:
  - {name: a, mass: 1, inertia: [1, 1, 1]}
joints:
  - {name: j, kind: revolute, parent: ground, child: a, axis: z, coordinate: q}
