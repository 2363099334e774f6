# expect: `q3` is not a coordinate of model `bian2017`
# at: 4:43
model: bian2017
tune: {parameter: k, ratio: "1:2", lock: [q3]}
duration: 1
