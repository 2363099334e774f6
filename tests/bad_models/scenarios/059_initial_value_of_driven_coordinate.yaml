# expect: `q1` is driven, its initial value comes from its formula
# at: 4:11
model: bian2017
initial: {q1: 0.1, u1: 0.01}
driven:
  q1: 0.15*sin(sqrt(2)*t/5)
duration: 2
outputs: [u1]
