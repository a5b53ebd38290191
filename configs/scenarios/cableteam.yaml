# Cable-team scenarios (names cableteam/<key>). The team's coordinates depend on its size
# and load (3 + 2n on a point mass, 6 + 2n on a plate), so these tasks hold the home.
hover:
  description: Hold the home configuration (RL default task)
  control_rate_hz: 100
  task: {kind: hover, duration_s: 10.0}
hover-noise:
  description: Hold home, 50 Hz outer loop, mocap 150 Hz / 5 ms, noise +-1 mm, +-1 deg
  control_rate_hz: 50
  task: {kind: hover, duration_s: 10.0}
  measurement:
    rate_hz: 150
    latency_s: 0.005
    position_noise_m: 0.001
    angle_noise_deg: 1.0
    velocity_noise_m_s: 0.01
# Team sizes and the plate by the scenario's system_config (team-spec fields, under the
# env's own n_quadrotors / load / cable_angle_deg arguments).
hover-n2:
  description: Hold home, a team of two (underactuated across the cables' plane)
  control_rate_hz: 100
  task: {kind: hover, duration_s: 10.0}
  system_config: {n_quadrotors: 2}
hover-n3:
  description: Hold home, a team of three (45 deg cables; the ACTS home is 40)
  control_rate_hz: 100
  task: {kind: hover, duration_s: 10.0}
  system_config: {n_quadrotors: 3}
hover-n5:
  description: Hold home, a team of five
  control_rate_hz: 100
  task: {kind: hover, duration_s: 10.0}
  system_config: {n_quadrotors: 5}
hover-n6:
  description: Hold home, a team of six
  control_rate_hz: 100
  task: {kind: hover, duration_s: 10.0}
  system_config: {n_quadrotors: 6}
hover-n7:
  description: Hold home, a team of seven
  control_rate_hz: 100
  task: {kind: hover, duration_s: 10.0}
  system_config: {n_quadrotors: 7}
hover-n8:
  description: Hold home, a team of eight
  control_rate_hz: 100
  task: {kind: hover, duration_s: 10.0}
  # 50 deg: neighbours 0.59 m apart at home (at the default 45 deg, 0.54 m against hulls of
  # 0.25 m radius, and the +-2 cm starts of seeds 103 and 107 touched at 0.01 s).
  system_config: {n_quadrotors: 8, cable_angle_deg: 50.0}
plate-hover:
  description: Hold home, four quadrotors on a plate (no baseline flies it; for policies)
  control_rate_hz: 100
  task: {kind: hover, duration_s: 10.0}
  system_config: {load: rigid_body}
# A lost quadrotor hangs a cable length below the load: at 2 m it stays clear of the floor,
# so its agent can end alone (multi-agent envs) while the team goes on.
fault-quad-lost:
  description: Hover at 2 m, a team of four; quadrotor 0 fails (no thrust) at t = 4 s
  control_rate_hz: 100
  task: {kind: hover, duration_s: 10.0}
  system_config: {load_position: [0.0, 0.0, 2.0]}
  faults:
    - {kind: motor, quadrotor: 0, start_time_s: 4.0, thrust_scale: 0.0}
# Loss of a quadrotor: teams of four and six (team-size families cableteamN/..., their
# system_config sets n_quadrotors: N) hover with the load at 3 m (the lost quadrotor hangs
# 1 m below it, and the load may sag where its fall jerks the cable); one quadrotor,
# drawn per episode, loses all thrust at a time drawn uniformly in 3-6 s, and hangs from
# its cable as dead weight. The load masses leave the live team a positive capacity margin
# gamma with that weight (multilift.envs.models.lost_quadrotor, before the flight, in each
# row as gamma_after_fault_static_n): 2.78 N for the four with its three cables spread
# evenly (-0.15 N at the home shape, which leaves the cable opposite the gap no tension),
# 8.94 N for the six spread evenly (4.15 N at the home shape).
cableteam4/fault-quad-lost:
  description: Hover at 3 m, a team of four, 0.3 kg; a drawn quadrotor fails (no thrust) at 3-6 s
  control_rate_hz: 100
  task: {kind: hover, duration_s: 10.0}
  system_config: {n_quadrotors: 4, load_mass: 0.3, load_position: [0.0, 0.0, 3.0]}
  faults:
    - {kind: motor, quadrotor: null, thrust_scale: 0.0,
       random: {start_time_s: [3.0, 6.0], quadrotor: true}}
cableteam6/fault-quad-lost:
  description: Hover at 3 m, a team of six, 0.65 kg; a drawn quadrotor fails (no thrust) at 3-6 s
  control_rate_hz: 100
  task: {kind: hover, duration_s: 10.0}
  system_config: {n_quadrotors: 6, load_mass: 0.65, load_position: [0.0, 0.0, 3.0]}
  faults:
    - {kind: motor, quadrotor: null, thrust_scale: 0.0,
       random: {start_time_s: [3.0, 6.0], quadrotor: true}}
# Recovery from a harsh start, a team of four on the point load: as acts/recovery (the
# distributions are documented there and in HarshStartConfig), 1 to 3 of the four
# quadrotors' cables slack; +-2 cm and +-2 deg of initial noise (the default) besides.
cableteam4/recovery:
  description: "Recovery, a team of four: load <= 0.5 m off, <= 1.5 m/s, tilts <= 30 deg, 1-3 cables slack"
  control_rate_hz: 100
  task:
    kind: hover
    duration_s: 10.0
    harsh_start:
      load_offset_max_m: 0.5
      speed_max_m_s: 1.5
      tilt_max_deg: 30.0
      slack_quadrotors: [1, 3]
      slack_shortening: [0.05, 0.3]
  system_config: {n_quadrotors: 4}
