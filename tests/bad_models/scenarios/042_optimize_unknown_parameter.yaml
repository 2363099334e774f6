# expect: `mass` is not a parameter of model `bian2017`
# at: 7:5
model: bian2017
duration: 1
optimize:
  parameters:
    mass: [0.05, 0.2]
