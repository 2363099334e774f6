# expect: a rolling constraint makes two speeds dependent (the contact point's two velocity components in the ground plane), found 1
# at: 9:16
bodies:
  - {name: a, mass: 1, inertia: [1, 2, 3]}
joints:
  - {name: j, kind: gimbal, parent: ground, child: a, coordinates: [a1, a2, a3]}
constraints:
  - rolling: {body: a, radius: 1, axis: y}
    dependent: [a1]
