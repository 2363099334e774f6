# expect: `.nan` is not a finite number
# at: 4:11
model: double_pendulum
duration: .nan
