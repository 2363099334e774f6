# expect: is too large for double precision
# at: 9:11
parameters:
  m: 1.0
  l: 2.0
inputs: [tau]
bodies:
  - name: arm
    mass: 1e309
    com: [l/2, 0, 0]
    inertia: [0, m*l^2/12, m*l^2/12]
joints:
  - name: pin
    kind: revolute
    parent: ground
    child: arm
    coordinate: q
forces:
  - {coordinate: q, value: tau}
points:
  - {name: tip, body: arm, at: [l, 0, 0]}
