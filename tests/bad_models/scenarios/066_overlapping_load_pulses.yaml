# expect: load pulses `events[0]` and `events[2]` both hold input `tau2` from t = 1.2 to 1.5: one would be dropped
# at: 8:21
model: double_pendulum
events:
  - {at: 1, duration: 0.5, load: {tau2: 0.3}}
  - {at: 1.5, duration: 0.5, load: {tau2: 0.1}}
  - at: 1.2
    load: {tau1: 1, tau2: -0.3}
    duration: 1
duration: 5
