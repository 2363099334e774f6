# expect: `k` is tuned here, so it cannot also be given a value
# at: 5:19
model: bian2017
parameters: {k: 12}
tune: {parameter: k, ratio: "1:2"}
duration: 1
