# Bearing-formation scenarios (names formation/<key>): fragments merged over
# configs/formation.yaml.
converge-n4:
  description: "4 agents, complete graph, random start: reach the desired bearings"
  n_agents: 4
