# expect: the summary window starts at `from` 10, not before the end of the run (10)
# at: 7:55
model: double_pendulum
initial: {q1: 0.1}
duration: 10
summary:
  - {name: settled, output: q1, settling: 0.01, from: 10}
