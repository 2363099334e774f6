# expect: `1e999` is too large for double precision
# at: 5:36
model: double_pendulum
duration: 1
integrator: {method: dopri5, atol: 1e999}
