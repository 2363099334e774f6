# expect: `arm\u{200b}` is not a valid name: it contains the invisible character U+200B
# at: 6:11
parameters:
  m: 1.0
bodies:
  - name: arm​
    mass: m
    inertia: [1, 1, 1]
joints:
  - {name: j, kind: revolute, parent: ground, child: arm, axis: z, coordinate: q}
