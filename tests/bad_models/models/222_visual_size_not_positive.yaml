# expect: the visual's `radius` of `a` is 0 at the default parameters; it must be positive
# at: 7:39
bodies:
  - name: a
    mass: 1
    inertia: [1, 1, 1]
    visual: {shape: cylinder, radius: 0, length: 1}
joints:
  - {name: j, kind: revolute, parent: ground, child: a, axis: z, coordinate: q}
