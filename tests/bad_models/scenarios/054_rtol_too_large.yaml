# expect: `rtol` 1e6 is outside what double precision can do: it must be from 1e-14 to 0.1
# at: 5:36
model: double_pendulum
duration: 1
integrator: {method: dopri5, rtol: 1e6, atol: 1e-12}
