description: >
  Paper Table 6 / Figs. 6-8: multiple IK solutions of (18, 18, 20) mm by
  multi-start (Table 3) with 10 start points and Nelder-Mead local solves; basins
  of attraction (Fig. 7) and the converged values for 10 to 40 starts (Fig. 8).
arm:
  modules: 4
  link_lengths_mm: [20]
targets_mm:
  - [18, 18, 20]
solver:
  name: nelder-mead
  history: true
multistart:
  kind: multistart
  starts: 10
  local_solver: nelder-mead
  starts_sweep: [10, 20, 30, 40]
seed: 6
