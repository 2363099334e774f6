# expect: the rk4 `step` 2 is longer than the duration 1
# at: 5:33
model: double_pendulum
duration: 1
integrator: {method: rk4, step: 2}
