# expect: `optimize.swarm` must be a whole number from 1 to 1e9
# at: 6:10
model: bian2017
duration: 1
optimize:
  swarm: 2.5
