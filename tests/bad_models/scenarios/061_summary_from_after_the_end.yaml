# expect: the summary window starts at `from` 12, not before the end of the run (10)
# at: 7:51
model: double_pendulum
initial: {q1: 0.1}
duration: 10
summary:
  - {name: peak_q1, output: q1, peak: true, from: 12}
