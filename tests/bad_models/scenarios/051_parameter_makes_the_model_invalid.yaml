# expect: with m1=-2 the model `double_pendulum` is not valid: mass of body `link1` is -2 at the parameters given; it must be positive
# at: 4:13
model: double_pendulum
parameters: {m1: -2}
duration: 1
