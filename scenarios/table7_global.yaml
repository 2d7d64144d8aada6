description: >
  Paper Table 7: the global minimum at six targets by the scatter-search global
  search (stage 1 from the zero configuration, then score- and basin-filtered
  trial points), Nelder-Mead local solves. Row 4 of the paper's table prints
  (-18, -18, 20) but its joint angles reach (-18, -18, -20); the printed target is
  used here.
arm:
  modules: 4
  link_lengths_mm: [20]
targets_mm:
  - [18, 18, 20]
  - [28, 28, 20]
  - [38, 35, 25]
  - [-18, -18, 20]
  - [-28, -28, 20]
  - [-38, -35, 25]
solver:
  name: nelder-mead
  history: false
multistart:
  kind: global
  starts: 10
  local_solver: nelder-mead
seed: 7
