# expect: the rk4 `step` 1e-12 gives 1.000e13 steps over the duration 10; at most 1e8
# at: 5:13
model: double_pendulum
duration: 10
integrator: {method: rk4, step: 1e-12}
