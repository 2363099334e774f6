# expect: missing the field `joints`
parameters:
  m: 1.0
  l: 2.0
inputs: [tau]
bodies:
  - name: arm
    mass: m
    com: [l/2, 0, 0]
    inertia: [0, m*l^2/12, m*l^2/12]
