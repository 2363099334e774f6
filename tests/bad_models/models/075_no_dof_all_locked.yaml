# expect: no degrees of freedom
parameters:
  m: 1.0
  l: 2.0
locked: {q: 0.1}
bodies:
  - name: arm
    mass: m
    com: [l/2, 0, 0]
    inertia: [0, m*l^2/12, m*l^2/12]
joints:
  - name: pin
    kind: revolute
    parent: ground
    child: arm
    coordinate: q
points:
  - {name: tip, body: arm, at: [l, 0, 0]}
