# expect: no degrees of freedom
# at: 13:3
parameters:
  m: 1.0
  l: 2.0
inputs: [tau]
bodies:
  - name: arm
    mass: m
    com: [l/2, 0, 0]
    inertia: [0, m*l^2/12, m*l^2/12]
joints:
  - name: pin
    kind: fixed
    parent: ground
    child: arm
forces:
points:
  - {name: tip, body: arm, at: [l, 0, 0]}
