description: >
  A thin uniform disk rolling without slipping on the horizontal ground plane z = 0
  (gravity along -z). Coordinates: the contact point's x and y, the heading psi (about
  the vertical), the lean theta (about the heading direction) and the spin phi (about
  the disk's axle). The two rolling constraints x' = r cos(psi) phi', y' = r sin(psi)
  phi' make x' and y' dependent; the independent speeds are psi', theta', phi'.
parameters:
  m: 1.0      # mass, kg
  r: 0.3      # radius, m
  g: 9.81     # m/s^2
gravity: [0, 0, -g]
bodies:
  - name: disk
    mass: m
    # Thin uniform disk: m r^2 / 2 about its axle (y), m r^2 / 4 about diameters.
    inertia: [m*r^2/4, m*r^2/2, m*r^2/4]
joints:
  - name: contact
    kind: custom
    parent: ground
    child: disk
    motions:
      - translate: {axis: x, coordinate: x}
      - translate: {axis: y, coordinate: y}
      - rotate: {axis: z, coordinate: psi}
      - rotate: {axis: x, coordinate: theta}
      - translate: {axis: z, distance: r}
      - rotate: {axis: y, coordinate: phi}
constraints:
  - {name: roll_x, equation: "x_d - r*cos(psi)*phi_d", dependent: x}
  - {name: roll_y, equation: "y_d - r*sin(psi)*phi_d", dependent: y}
points:
  - {name: center, body: disk, at: [0, 0, 0]}
