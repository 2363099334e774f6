# expect: `atol` 0e0 must be positive and finite
# at: 5:36
model: double_pendulum
duration: 1
integrator: {method: dopri5, atol: 0}
