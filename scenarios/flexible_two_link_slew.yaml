description: >
  A rest-to-rest slew of the two-flexible-link arm: the shoulder turns by A1 = 90 degrees
  and the elbow by A2 = -45 degrees along cycloidal profiles of T = 2 s (zero rate and
  acceleration at both ends), then both joints hold. The links bend while the arm
  accelerates and ring afterwards at their first coupled frequencies; the effort columns
  are the joint torques the motion takes.
model: flexible_two_link
define: {A1: pi/2, A2: -pi/4, T: 2}
driven:
  th1: "if(t < T, A1*(t/T - sin(2*pi*t/T)/(2*pi)), A1)"
  th2: "if(t < T, A2*(t/T - sin(2*pi*t/T)/(2*pi)), A2)"
duration: 5
output_step: 0.002
integrator: {method: dopri5, rtol: 1e-10, atol: 1e-12}
outputs: [u11, u21, tip.x, tip.y, effort.th1, effort.th2]
summary:
  - {name: peak_u11, output: u11, peak: true}
  - {name: peak_u21, output: u21, peak: true}
  - {name: residual_u21, output: u21, peak: true, from: 2}
  - {name: peak_torque1, output: effort.th1, peak: true}
plot: [[u11, u21], [effort.th1, effort.th2]]
