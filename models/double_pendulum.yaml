description: >
  Planar double pendulum under gravity: two uniform rods pinned in series, angles q1
  (link1 from the x axis) and q2 (link2 relative to link1), gravity along -y.
parameters:
  m1: 1.0     # kg
  l1: 1.0     # m
  m2: 1.0
  l2: 1.0
  g: 9.81     # m/s^2
inputs: [tau1, tau2]
gravity: [0, -g, 0]
bodies:
  - name: link1
    mass: m1
    com: [l1/2, 0, 0]
    inertia: [0, m1*l1^2/12, m1*l1^2/12]
  - name: link2
    mass: m2
    com: [l2/2, 0, 0]
    inertia: [0, m2*l2^2/12, m2*l2^2/12]
joints:
  - name: shoulder
    kind: revolute
    parent: ground
    child: link1
    axis: z
    coordinate: q1
  - name: elbow
    kind: revolute
    parent: link1
    child: link2
    origin: [l1, 0, 0]
    axis: z
    coordinate: q2
forces:
  - coordinate: q1
    value: tau1
  - coordinate: q2
    value: tau2
points:
  - name: tip
    body: link2
    at: [l2, 0, 0]
