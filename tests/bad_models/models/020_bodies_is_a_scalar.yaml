# expect: `bodies` must be a list, found a scalar
bodies: arm
joints: []
