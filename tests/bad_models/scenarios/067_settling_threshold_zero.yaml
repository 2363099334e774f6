# expect: the threshold 0 is not positive: no output ever stays below it
# at: 7:42
model: double_pendulum
initial: {q1: 0.1}
duration: 10
summary:
  - {name: settle, output: q1, settling: 0}
