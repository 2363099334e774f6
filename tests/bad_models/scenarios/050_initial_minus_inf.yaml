# expect: `-.inf` is not a finite number
# at: 5:15
model: double_pendulum
duration: 1
initial: {q1: -.inf}
