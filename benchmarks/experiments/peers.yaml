# gwac against its peers: paper-like scenes, an imported game map and a recorded crowd.
#   .venv/bin/gwac bench run benchmarks/experiments/peers.yaml --out peers.db
#   .venv/bin/gwac bench report peers.db --out peers-report
# (the peers need `pip install "gwac[peers]"`; a missing one is skipped with one line)
experiment: peers
description: >-
  Static planners (path length against the exact optimum, planning time) and on-line
  strategies (arrival time, contacts) on env1/env2 scenes, the MovingAI arena map imported
  with three of its longest queries, and two windows of the UCY Zara crowd.
scenes:
  - {generate: env1, seeds: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9]}
  - {generate: env2, seeds: [0, 1, 2, 3, 4]}
  - {file: "maps/*.json", kind: maps}
  - {file: "crowds/*.yaml", kind: crowds}
runs:
  - {planner: gwac-exact}
  - {planner: gwac-ga, seeds: [0, 1, 2]}
  - {planner: extremitypathfinder}
  - {planner: pyvisgraph}
  - {planner: ompl-rrtstar, seeds: [0, 1], params: {budget_s: 1.0}, time_limit_s: 5}
  - {planner: ompl-bitstar, seeds: [0, 1], params: {budget_s: 1.0}, time_limit_s: 5}
  - {planner: ompl-prmstar, seeds: [0, 1], params: {budget_s: 1.0}, time_limit_s: 5}
  - {simulate: gwac}
  - {simulate: gwac-steer}
  - {simulate: vo}
  - {simulate: orca}
  - {simulate: wait}
time_limit_s: 120
