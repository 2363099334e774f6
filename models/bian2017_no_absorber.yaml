description: >
  System A without the absorber: planar arm in a horizontal plane (no gravity); rigid
  link 1 pinned at the origin, flexible link 2 (one clamped-free assumed mode, unit tip
  deflection, foreshortening) with a tip mass. Coordinates q1, q2, u1.
parameters:
  l1: 1.0          # link 1 length, m
  m1: 19.625       # link 1 mass (steel 0.05 x 0.05, density 7850), kg
  l2: 1.0          # link 2 length, m
  m2: 0.4065       # link 2 mass (aluminium 0.003 x 0.05, density 2710), kg
  EI2: 7.9875      # link 2 flexural rigidity (E = 71e9), N m^2
  mB: 0.2          # tip mass, kg
  c11: 0.002       # structural damping of the mode, N s/m
inputs: [tau1, tau2]
bodies:
  - name: link1
    mass: m1
    com: [l1/2, 0, 0]
    inertia: [0, m1*l1^2/12, m1*l1^2/12]
  - name: link2
    beam:
      length: l2
      mass: m2
      EI: EI2
      axis: x
      deflection: y
      modes: 1
      shapes: clamped_free
      normalization: tip
      coordinates: [u1]
      damping: [c11]
    point_masses:
      - {at: l2, mass: mB}
joints:
  - {name: shoulder, kind: revolute, parent: ground, child: link1, axis: z, coordinate: q1}
  - {name: elbow, kind: revolute, parent: link1, child: link2, origin: [l1, 0, 0], axis: z, coordinate: q2}
forces:
  - {coordinate: q1, value: tau1}
  - {coordinate: q2, value: tau2}
points:
  - {name: tip, body: link2, at: l2}
