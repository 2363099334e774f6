# expect: unexpected character `😀` in formula
description: >
  System A (Bian, Gao, Fan, J. Comput. Nonlinear Dyn. 12 (2017) 041006): planar arm in a
  horizontal plane (no gravity); rigid link 1 pinned at the origin, flexible link 2 (one
  clamped-free assumed mode, unit tip deflection, foreshortening) with a tip mass, and a
  slider absorber on link 2 at x = r moving along the local normal of the deformed beam.
  Coordinates q1, q2 (joint angles), u1 (tip deflection), s (absorber displacement).
parameters:
  l1: 1.0          # link 1 length, m
  m1: 19.625       # link 1 mass (steel 0.05 x 0.05, density 7850), kg
  l2: 1.0          # link 2 length, m
  m2: 0.4065       # link 2 mass (aluminium 0.003 x 0.05, density 2710), kg
  EI2: 7.9875      # link 2 flexural rigidity (E = 71e9), N m^2
  mB: 0.2          # tip mass, kg
  r: 0.5           # absorber position along link 2, m
  m: 0.05          # absorber mass, kg
  sa: 0.05         # absorber equilibrium offset, m
  # Absorber stiffness for 1:2 internal resonance of the (u1, s) subsystem at these
  # parameters (larger root of w2 = 2 w1), N/m; the tuning command will compute it.
  k: 15.550490003624141
  c: 0.008         # absorber damping (the paper's c22), N s/m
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
absorbers:
  - name: absorber
    body: link2
    at: r
    mass: m
    offset: sa
    direction: normal
    coordinate: s
    spring: k
    damper: c
forces:
  - {coordinate: q1, value: tau1}
  - {coordinate: q2, value: ta😀u2}
