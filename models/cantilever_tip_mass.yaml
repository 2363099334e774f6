description: >
  A uniform cantilever clamped to the ground with a point mass at its tip: the aluminium
  link of System A (l = 1 m, 0.4065 kg/m, EI = 7.9875 N m^2, tip mass 0.2 kg) with three
  clamped-free assumed modes (tip-normalized, no foreshortening term without rotation).
  Its natural frequencies converge to the exact ones of the Euler-Bernoulli frequency
  equation with a tip mass: `kanegen modes cantilever_tip_mass`.
parameters:
  l: 1.0        # length, m
  rho: 0.4065   # mass per length, kg/m
  EI: 7.9875    # flexural rigidity, N m^2
  mt: 0.2       # tip mass, kg
bodies:
  - name: beam
    beam:
      length: l
      mass_per_length: rho
      EI: EI
      modes: 3
      shapes: clamped_free
      coordinates: [u1, u2, u3]
    point_masses:
      - {at: l, mass: mt}
joints:
  - {name: clamp, kind: fixed, parent: ground, child: beam}
points:
  - {name: tip, body: beam, at: l}
