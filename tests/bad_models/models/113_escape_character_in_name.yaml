# expect: the file contains a control character (U+001B), which YAML does not allow
# at: 8:12
parameters:
  m: 1.0
  l: 2.0
inputs: [tau]
bodies:
  - name: a[31mrm
    mass: m
    com: [l/2, 0, 0]
    inertia: [0, m*l^2/12, m*l^2/12]
joints:
  - name: pin
    kind: revolute
    parent: ground
    child: a[31mrm
    coordinate: q
forces:
  - {coordinate: q, value: tau}
points:
  - {name: tip, body: arm, at: [l, 0, 0]}
