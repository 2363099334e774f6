# expect: ratio `1/2` is not of the form p:q
# at: 4:29
model: bian2017
tune: {parameter: k, ratio: 1/2}
duration: 1
