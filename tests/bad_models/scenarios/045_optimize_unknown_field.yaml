# expect: unknown field `particles`
model: bian2017
duration: 1
optimize:
  particles: 20
