# expect: `output_step` 5 is longer than the duration 2: the run would have one sample
# at: 5:14
model: double_pendulum
duration: 2
output_step: 5
