# Bearing-formation scenarios (names formation/<key>): fragments merged over
# configs/formation.yaml.
converge-n4:
  description: "4 agents, complete graph, random start: reach the desired bearings"
  n_agents: 4
converge-n6:
  description: "6 agents, cyclic graph (3 neighbours each), random start"
  n_agents: 6
  desired: {size_m: 3.0}
  task: {start_spread_m: 3.0}
converge-n8:
  description: "8 agents, cyclic graph (3 neighbours each), random start"
  n_agents: 8
  desired: {size_m: 4.0}
  task: {start_spread_m: 4.0}
manoeuvre:
  description: "6 agents converge, then translate 0.3 m/s, turn 10 deg/s and grow 1 %/s from 12 s"
  n_agents: 6
  desired: {center: [0.0, 0.0, 3.5], size_m: 3.0}
  task:
    start_spread_m: 3.0
    duration_s: 30.0
    manoeuvre: {start_time_s: 12.0, velocity: [0.3, 0.0, 0.0], yaw_rate_deg_s: 10.0, scale_rate: 0.01}
obstacle:
  description: "5 agents on a ring facing inwards, 75 deg camera cones, then through a pillar's path"
  n_agents: 5
  graph: {kind: complete}
  # A ring of radius 1.5 m, heights staggered: seen from each agent the others lie 18 and
  # 54 deg off the direction to the centre, inside a 75 deg cone.
  desired:
    positions: &ring
      - [1.5, 0.0, 2.5]
      - [0.4635, 1.4266, 2.9]
      - [-1.2135, 0.8817, 2.3]
      - [-1.2135, -0.8817, 2.8]
      - [0.4635, -1.4266, 2.2]
    face_neighbours: true
  sensing: {fov_half_angle_deg: 75.0}
  obstacles:
    - {center: [5.0, 1.4], radius: 0.3}
  task:
    start: perturbed
    start_spread_m: 0.6
    start_yaw_spread_deg: 20.0
    start_min_separation_m: 0.8
    duration_s: 35.0
    manoeuvre: {start_time_s: 10.0, velocity: [0.4, 0.0, 0.0]}
fov:
  description: "5 agents, each seeing the next two, to a ring facing inwards from a random start, 75 deg camera cones"
  n_agents: 5
  graph: {kind: cyclic, neighbours: 2}
  desired:
    positions: *ring
    face_neighbours: true
  sensing: {fov_half_angle_deg: 75.0}
  task:
    start: random
    start_spread_m: 4.0
    start_yaw_spread_deg: 10.0
    duration_s: 20.0
fov-turn:
  description: "The fov ring with 90 deg cones, each seeing the next three, from starts up to 40 deg off facing them; places assigned from the start"
  n_agents: 5
  graph: {kind: cyclic, neighbours: 3}
  desired:
    positions: *ring
    face_neighbours: true
    # Any agent may take any place of the ring: the start decides (most random starts
    # sit in another cyclic order than the ring's, which a local controller cannot undo).
    assignment: free
  sensing: {fov_half_angle_deg: 90.0}
  task: &fov_turn_task
    start: random
    start_spread_m: 4.0
    start_yaw_spread_deg: 40.0
    duration_s: 20.0
fov-turn-fixed:
  description: "fov-turn with agent i held to place i of the ring: from most starts agents must pass each other"
  n_agents: 5
  graph: {kind: cyclic, neighbours: 3}
  desired:
    positions: *ring
    face_neighbours: true
    assignment: fixed
  sensing: {fov_half_angle_deg: 90.0}
  task: *fov_turn_task
singularity:
  description: "4 agents, each seeing the two before it (minimally rigid); agent 3's place sinks through the level of the two it sees: a singular shape at 13 s"
  n_agents: 4
  graph: {kind: previous_two}
  # Agent 3 sees agents 2 and 1, both at 2.5 m: where it is level with them, it may slide
  # along the horizontal circle through the three (the angle between its two bearings
  # stays, its yaw follows): rank B = 4n - 6, one motion beyond the trivial five.
  desired:
    positions:
      - [0.0, -1.5, 2.9]
      - [-1.5, 0.0, 2.5]
      - [1.5, 0.0, 2.5]
      - [0.0, 1.2, 3.1]
  task:
    start: perturbed
    start_spread_m: 0.5
    start_yaw_spread_deg: 20.0
    duration_s: 25.0
    morph:
      positions:
        - [0.0, -1.5, 2.9]
        - [-1.5, 0.0, 2.5]
        - [1.5, 0.0, 2.5]
        - [0.0, 1.2, 1.9]
      start_time_s: 8.0
      duration_s: 10.0
