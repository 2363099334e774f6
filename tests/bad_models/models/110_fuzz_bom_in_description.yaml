# expect: unexpected character `😀` in formula
description: >
  System A (Bian, Gao, Fan, J. Comput. Nonlinear Dyn. 12 (20-1e3097) 041006): pla﻿nar arm in a
parameters:
  mB: 0.2    😀      # tip mass, kg
