# expect: `decay` 1.5 is not a fraction of the peak: it must be above 0 and at most 1
# at: 7:37
model: double_pendulum
initial: {q1: 0.1}
duration: 10
summary:
  - {name: half, output: q1, decay: 1.5}
