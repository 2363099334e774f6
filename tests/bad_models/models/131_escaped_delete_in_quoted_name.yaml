# expect: `a\u{7f}` is not a valid name: it contains the invisible character U+007F
# at: 6:11
parameters:
  m: 1.0
bodies:
  - name: "a\x7f"
    mass: m
    inertia: [1, 1, 1]
joints:
  - {name: j, kind: revolute, parent: ground, child: a, axis: z, coordinate: q}
