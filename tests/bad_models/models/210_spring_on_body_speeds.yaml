# expect: joint `j`: a spring on a rotation with body angular velocities as speeds is not supported
# at: 6:77
bodies:
  - {name: a, mass: 1, inertia: [1, 2, 3]}
joints:
  - {name: j, kind: gimbal, parent: ground, child: a, speeds: body, spring: 3, coordinates: [a1, a2, a3]}
