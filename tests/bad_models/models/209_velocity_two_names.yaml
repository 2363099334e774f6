# expect: a free joint's velocity has 3 speeds, found 2
# at: 6:63
bodies:
  - {name: a, mass: 1, inertia: [1, 2, 3]}
joints:
  - {name: j, kind: free, parent: ground, child: a, velocity: [vx, vy], coordinates: [x, y, z, a1, a2, a3]}
