# The default benchmark suite: `multilift bench` with no arguments runs all of it.
seeds: 2
runs:
  - system: acts
    controllers: [backstepping]
    scenarios:
      - acts/hover
      - acts/trig-200hz
      - acts/trig-50hz
      - acts/trig-50hz-noise
      - acts/trig-30hz-noise
      - acts/quintic
      - acts/mass-error
  - system: flycrane
    controllers: [robust-kinematic]
    scenarios:
      - flycrane/nominal
      - flycrane/cable-error
      - flycrane/disturbance
      - flycrane/fast
experiments:
  - acts/dynamic-limit
  - acts/wrench-limit
