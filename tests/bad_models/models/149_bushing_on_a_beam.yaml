# expect: a bushing joins the frames of rigid bodies; `arm` is a beam
# at: 10:36
bodies:
  - {name: hub, mass: 1, inertia: [1, 1, 1]}
  - {name: arm, beam: {length: 1, mass: 0.5, EI: 10, modes: 2}}
joints:
  - {name: hub_joint, kind: revolute, parent: ground, child: hub, coordinate: th}
  - {name: root, kind: fixed, parent: hub, child: arm}
forces:
  - {bushing: [{body: hub}, {body: arm}], stiffness: [1, 1, 1, 1, 1, 1]}
