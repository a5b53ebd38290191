# The full benchmark suite: `multilift bench --suite full` runs all of it (the default,
# `--suite quick`, is configs/bench.yaml).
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
  # Decentralized baselines beside the centralized ones, under per-agent noise and
  # communication loss (NC: the others' desired states).
  - system: acts
    controllers: [backstepping, backstepping-decentralized, backstepping-nc]
    scenarios: [acts/agent-noise, acts/comm-loss]
  - system: flycrane
    controllers: [robust-kinematic, robust-kinematic-decentralized]
    scenarios: [flycrane/agent-noise, flycrane/comm-loss]
  # Cable teams of any size (multilift/CableTeam-v1, four quadrotors on a point mass by
  # default): the ACTS backstepping on minimum-norm tensions and its decentralized forms.
  - system: cableteam
    controllers: [team-backstepping, team-backstepping-decentralized, team-backstepping-nc]
    scenarios: [cableteam/hover, cableteam/hover-noise, cableteam/hover-n6, cableteam/hover-n8]
  # Recovery from harsh starts (task.harsh_start; success: on target over the last 2 s):
  # each cable system's classical baselines, centralized and decentralized (the states
  # communicated; NC: the others' desired states).
  - system: acts
    controllers: [backstepping, backstepping-decentralized, backstepping-nc]
    scenarios: [acts/recovery]
  - system: cableteam
    controllers: [team-backstepping, team-backstepping-decentralized, team-backstepping-nc]
    scenarios: [cableteam4/recovery]
  - system: flycrane
    controllers: [robust-kinematic, robust-kinematic-decentralized]
    scenarios: [flycrane/recovery]
  # The Flying Parallel Robot: impedance on the wrench observer (mocap state) beside the
  # decentralized C- and NC-controllers, whose quadrotors see the platform through the
  # paper's virtual camera (2 cm, 2 deg Gaussian noise).
  - system: fpr
    controllers: [impedance, decentralized-c, decentralized-nc]
    scenarios: [fpr/hover, fpr/track, fpr/teleop, fpr/external-wrench, fpr/contact]
  # Bearing formations: the gradient controller of Schiano et al. against the paper's MPC.
  - system: formation
    controllers: [bearing-gradient, bearing-mpc]
    scenarios:
      - formation/converge-n4
      - formation/converge-n6
      - formation/converge-n8
      - formation/manoeuvre
      - formation/obstacle
      - formation/fov
      - formation/fov-turn
      - formation/fov-turn-fixed
      - formation/singularity
experiments:
  - acts/dynamic-limit
  - acts/wrench-limit
