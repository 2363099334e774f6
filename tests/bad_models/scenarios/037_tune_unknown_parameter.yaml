# expect: `kk` is not a parameter of model `bian2017`
# at: 4:19
model: bian2017
tune: {parameter: kk, ratio: "1:2"}
duration: 1
