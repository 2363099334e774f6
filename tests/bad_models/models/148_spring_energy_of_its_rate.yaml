# expect: a spring's `energy` is a formula of its `stretch` (and parameters), not of its `rate`
# at: 9:74
parameters: {k: 20, L0: 0.5}
bodies:
  - {name: b, mass: 0.5, inertia: [0.05, 0.05, 0.05]}
joints:
  - {name: j, kind: prismatic, parent: ground, child: b, axis: x, coordinate: x}
forces:
  - {between: [{body: ground}, {body: b}], tension: "k*stretch", energy: "rate^2", rest: L0}
