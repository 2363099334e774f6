# expect: `output_step` 1e-300 gives 1.000e300 samples over the duration 1; at most 1e7
# at: 5:14
model: double_pendulum
duration: 1
output_step: 1e-300
