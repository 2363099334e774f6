# expect: beam `arm` names the deflection axis `y` twice
# at: 5:76
bodies:
  - {name: hub, mass: 1, inertia: [1, 1, 1]}
  - {name: arm, beam: {length: 1, mass: 0.5, EI: 10, modes: 2, deflection: [y, y]}}
joints:
  - {name: hub_joint, kind: revolute, parent: ground, child: hub, coordinate: th}
  - {name: root, kind: fixed, parent: hub, child: arm}
