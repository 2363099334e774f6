description: >
  Chaplygin sleigh: a rigid body on a horizontal plane, its knife edge at the body frame's
  origin P allowing no sideways slip; the mass centre G is a distance a ahead of P along
  the blade (the body x axis). The body moves on a free joint with the origin's velocity
  and the angular velocity in the body frame as speeds (vx, vy, vz, wx, wy, wz); four
  constraints keep it on the plane (vz = wx = wy = 0) and the knife edge from slipping
  (vy = 0), so the independent speeds are vx (along the blade) and wz (the turn rate).
parameters:
  m: 2.0      # mass, kg
  a: 0.4      # from the knife edge to the mass centre along the blade, m
  IG: 0.1     # moment of inertia about the vertical through G, kg m^2
bodies:
  - name: sleigh
    mass: m
    com: [a, 0, 0]
    inertia: [IG, IG, IG]
joints:
  - name: plane
    kind: free
    parent: ground
    child: sleigh
    coordinates: [x, y, z, ax, ay, az]
    speeds: [wx, wy, wz]
    velocity: [vx, vy, vz]
constraints:
  - {name: knife_edge, equation: "vy", dependent: vy}
  - {name: on_plane, equation: "vz", dependent: vz}
  - {name: no_roll, equation: "wx", dependent: wx}
  - {name: no_pitch, equation: "wy", dependent: wy}
points:
  - {name: edge, body: sleigh, at: [0, 0, 0]}
  - {name: centre, body: sleigh, at: [a, 0, 0]}
