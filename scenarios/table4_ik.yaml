description: >
  Paper Table 4 / Fig. 4 / Fig. 5: IK of the 9-DOF arm (five 20 mm links) at six
  task-space targets with the paper's method, Nelder-Mead on f = D^2 (Eq. 5),
  polished and verified. Row 4 of the paper's table prints (-18, -18, -20) but its
  joint angles reach (-18, -18, +20); the printed target is used here (both are
  reachable).
arm:
  modules: 4
  link_lengths_mm: [20]
targets_mm:
  - [18, 18, 20]
  - [28, 28, 20]
  - [38, 35, 25]
  - [-18, -18, -20]
  - [-28, -28, 20]
  - [-38, -35, 25]
solver:
  name: nelder-mead
  history: true
seed: 4
