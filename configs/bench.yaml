# The quick benchmark suite, the default of `multilift bench` and `./run bench`: every
# system and every baseline of the full suite (configs/bench_full.yaml, `--suite full`) on
# the papers' headline scenarios, and a part of each limit experiment, in a few minutes on
# 2 cores. Each run and experiment row is the one the full suite gives for the same
# (system, controller, scenario, seed) or (experiment, value).
seeds: 2
runs:
  # Hover, and the ACTS paper's simulation study: 200 Hz, 30 Hz with noise, a 1 % mass error.
  - system: acts
    controllers: [backstepping]
    scenarios: [acts/hover, acts/trig-200hz, acts/trig-30hz-noise, acts/mass-error]
  # The Fly-Crane paper's nominal and disturbance experiments.
  - system: flycrane
    controllers: [robust-kinematic]
    scenarios: [flycrane/nominal, flycrane/disturbance]
  # Decentralized baselines beside the centralized ones, under per-agent noise.
  - system: acts
    controllers: [backstepping, backstepping-decentralized, backstepping-nc]
    scenarios: [acts/agent-noise]
  - system: flycrane
    controllers: [robust-kinematic-decentralized]
    scenarios: [flycrane/agent-noise]
  # Cable teams of any size (multilift/CableTeam-v1, four quadrotors on a point mass by
  # default): the ACTS backstepping on minimum-norm tensions and its decentralized forms.
  - system: cableteam
    controllers: [team-backstepping, team-backstepping-decentralized, team-backstepping-nc]
    scenarios: [cableteam/hover]
  # The Flying Parallel Robot pushing on a wall: impedance, and the C- and NC-controllers.
  - system: fpr
    controllers: [impedance, decentralized-c, decentralized-nc]
    scenarios: [fpr/contact]
  # Bearing formations: the gradient controller of Schiano et al. against the paper's MPC
  # (the MPC costs 10-25 s of CPU a run: on the base scenario only).
  - system: formation
    controllers: [bearing-gradient, bearing-mpc]
    scenarios: [formation/converge-n4]
  - system: formation
    controllers: [bearing-gradient]
    scenarios: [formation/obstacle, formation/fov]
# The dynamic limit whole; the wrench limit at the lightest, a middle and the heaviest
# load (all six: `--suite full`).
experiments:
  - acts/dynamic-limit
  - {name: acts/wrench-limit, values: [1.15, 1.65, 2.15]}
