# expect: a `sphere` visual has no `size`
# at: 7:42
bodies:
  - name: a
    mass: 1
    inertia: [1, 1, 1]
    visual: {shape: sphere, radius: 0.1, size: [1, 2, 3]}
joints:
  - {name: j, kind: revolute, parent: ground, child: a, axis: z, coordinate: q}
