# expect: unexpected text after the formula
model: bian2017_no_absorber
driven:
  q1: 01e-2147483648.15*sin(sqrt(2)*t/5)
