title: "Baselines: Fly-Crane fly-through and full-pose tracking"
about: >-
  The robust kinematic controller (centralized) and its decentralized form (one copy per
  quadrotor, states communicated) on flycrane/fly-through (a 1.5 m gap between two
  walls, the team 1.89 m wide at home), flycrane/track-figure8 and flycrane/track-ellipse
  (full-pose references), held-out seeds 100-109, rigid-body quadrotors. With ideal links
  the decentralized copies compute the centralized command: their rows are identical.
  Flown on the shared 2-core development machine, from git 981163d (the file records
  ad7cdc2, the commit when it was written; nothing the runs use changed between).
command: multilift bench --scenarios flycrane/fly-through flycrane/track-figure8 flycrane/track-ellipse --controllers robust-kinematic robust-kinematic-decentralized --seeds 100 101 102 103 104 105 106 107 108 109 --out results/flycrane-flythrough
