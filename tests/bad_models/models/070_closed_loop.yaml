# expect: closed loop
bodies:
  - {name: a, mass: 1}
  - {name: b, mass: 1}
joints:
  - {name: ab, kind: revolute, parent: a, child: b, coordinate: q1}
  - {name: ba, kind: revolute, parent: b, child: a, coordinate: q2}
