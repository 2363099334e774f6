# expect: is too large for double precision
parameters:
  m1: 1.0     # kg
  m2: 1.0
bodies:
  - name: link1
    mass: m1
  - name: link2
    mass: m2
joints:
  - name: shoulder
    kind: revolute
    parent: ground
    child: link1
    coordinate: q1
  - name: elbow
    kind: revolute
    parent: link1
    child: link2
    coordinate: q2
forces:
  - coordinate: q1
    value: 1e309
