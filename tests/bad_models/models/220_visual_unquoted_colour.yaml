# expect: the colour is empty
# at: 8:7
bodies:
  - name: a
    mass: 1
    inertia: [1, 1, 1]
    visual:
      colour: #d08030
joints:
  - {name: j, kind: revolute, parent: ground, child: a, axis: z, coordinate: q}
