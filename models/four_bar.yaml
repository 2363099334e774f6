description: >
  Planar four-bar linkage under gravity (along -y): the crank (length l1) turns about the
  ground pin A at the origin by q1 (from the x axis), the coupler (length l2) about the
  crank's tip by q2 (relative to the crank), the rocker (length l3) about the ground pin
  D at (d, 0) by q3 (from the x axis). The coupler's tip and the rocker's tip are joined
  (the loop): two configuration constraints determine q2 and q3 from q1. Uniform rods.
parameters:
  l1: 0.4
  l2: 1.0
  l3: 0.8
  d: 1.1
  m1: 1.0
  m2: 2.0
  m3: 1.5
  g: 9.81
gravity: [0, -g, 0]
bodies:
  - {name: crank, mass: m1, com: [l1/2, 0, 0], inertia: [0, m1*l1^2/12, m1*l1^2/12]}
  - {name: coupler, mass: m2, com: [l2/2, 0, 0], inertia: [0, m2*l2^2/12, m2*l2^2/12]}
  - {name: rocker, mass: m3, com: [l3/2, 0, 0], inertia: [0, m3*l3^2/12, m3*l3^2/12]}
joints:
  - {name: A, kind: revolute, parent: ground, child: crank, coordinate: q1}
  - {name: B, kind: revolute, parent: crank, child: coupler, origin: [l1, 0, 0], coordinate: q2}
  - {name: D, kind: revolute, parent: ground, child: rocker, origin: [d, 0, 0], coordinate: q3}
constraints:
  - {name: loop_x, position: "l1*cos(q1) + l2*cos(q1 + q2) - d - l3*cos(q3)", dependent: q2}
  - {name: loop_y, position: "l1*sin(q1) + l2*sin(q1 + q2) - l3*sin(q3)", dependent: q3}
points:
  - {name: C, body: coupler, at: [l2, 0, 0]}
  - {name: C_rocker, body: rocker, at: [l3, 0, 0]}
