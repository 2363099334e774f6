# expect: flexural rigidity of beam `arm` is -10
# at: 9:11
parameters: {L: 2.0, rho: 0.5, EI: 10.0, mt: 0.1, ma: 0.05, k: 3.0}
bodies:
  - name: arm
    beam:
      length: L
      mass_per_length: rho
      EI: -EI
      modes: 2
    point_masses:
      - {at: L, mass: mt}
joints:
  - {name: hub, kind: revolute, parent: ground, child: arm, axis: z, coordinate: th}
absorbers:
  - {name: tmd, body: arm, at: L/2, mass: ma, coordinate: s, spring: k}
points:
  - {name: mid, body: arm, at: L/2}
