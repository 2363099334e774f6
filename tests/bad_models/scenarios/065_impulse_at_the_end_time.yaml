# expect: an event at the end time t = 5 would never act: the run ends there
# at: 5:9
model: double_pendulum
events:
  - at: 5
    impulse: {point: tip, direction: [0, 1, 0], magnitude: 0.1}
duration: 5
