# expect: unknown name `zz`
# at: 8:7
parameters:
  m: 1.0
bodies:
  - name: a
    mass: >
      m +
      zz
    inertia: [1, 1, 1]
joints:
  - {name: j, kind: revolute, parent: ground, child: a, axis: z, coordinate: q}
