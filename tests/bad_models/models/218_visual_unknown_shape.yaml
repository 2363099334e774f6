# expect: `cone` is not a shape the view draws
# at: 5:21
bodies:
  - name: a
    visual: {shape: cone}
    mass: 1
    inertia: [1, 1, 1]
joints:
  - {name: j, kind: revolute, parent: ground, child: a, axis: z, coordinate: q}
