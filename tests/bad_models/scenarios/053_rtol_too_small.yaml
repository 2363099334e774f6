# expect: `rtol` 1e-300 is outside what double precision can do: it must be from 1e-14 to 0.1
# at: 5:36
model: double_pendulum
duration: 1
integrator: {method: dopri5, rtol: 1e-300}
