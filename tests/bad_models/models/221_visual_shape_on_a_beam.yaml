# expect: body `b` is a beam: the view draws its deformed centre line
# at: 5:21
bodies:
  - name: b
    visual: {shape: box, size: [1, 0.1, 0.1]}
    beam: {length: 1, mass: 1, EI: 10, axis: x, deflection: y, modes: 1, coordinates: [u1]}
joints:
  - {name: j, kind: revolute, parent: ground, child: b, axis: z, coordinate: q}
