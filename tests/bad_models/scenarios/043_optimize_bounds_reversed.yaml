# expect: bounds of `m` must be [LO, HI] with LO < HI
# at: 7:8
model: bian2017
duration: 1
optimize:
  parameters:
    m: [0.2, 0.05]
