description: >
  The Table 4 targets with the constraint formulation: InverseKinematics with a
  position constraint on the tip frame, solved by SNOPT (SQP), polished and verified.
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
  name: snopt
  history: true
seed: 4
