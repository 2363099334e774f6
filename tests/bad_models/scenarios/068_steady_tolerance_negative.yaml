# expect: the tolerance -0.01 is not positive: no output ever stays below it
# at: 7:39
model: double_pendulum
initial: {q1: 0.1}
duration: 10
summary:
  - {name: still, output: q1, steady: -0.01}
