# expect: cannot tune `k`: no value of `k` in [100, 200] gives w2/w1 = 2
# at: 4:7
model: bian2017
tune: {parameter: k, ratio: "1:2", range: [100, 200]}
duration: 1
