# expect: with r=1.5 the model `bian2017` is not valid: position 1.5 is outside the beam (0 to 1 at the parameters given)
# at: 4:13
model: bian2017
parameters: {r: 1.5}
duration: 1
