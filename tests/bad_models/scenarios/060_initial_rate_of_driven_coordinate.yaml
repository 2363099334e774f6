# expect: `q2` is driven, its initial rate comes from its formula
# at: 4:20
model: double_pendulum
initial: {q1: 0.1, q2_d: 0.5}
driven: {q2: 0.2*cos(t)}
duration: 2
