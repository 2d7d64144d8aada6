description: >
  Fig. 13: obstacles of different shapes (sphere, cylinder, cone, box) and the
  paper's four targets (5, 25, 25), (22, 15, 30), (10, 30, 30), (24, 12, 25) mm.
  Positions are ours (the paper gives none): a vertical post next to the base's
  +x side and a block under the targets cut across the short routes from the
  shoulder, a cone stands on the floor on the +y side of the base, and a sphere
  hangs above the targets, so most obstacle-free IK solutions hit something.
arm:
  modules: 4
  link_lengths_mm: [20]
obstacles:
  - {name: ball, kind: sphere, position_mm: [14, 22, 40], radius_mm: 6}
  - {name: post, kind: cylinder, position_mm: [14, 4, 22], radius_mm: 3, height_mm: 44}
  - {name: cone, kind: cone, position_mm: [-2, 18, 0], radius_mm: 7, height_mm: 24}
  - {name: block, kind: box, position_mm: [18, 24, 18], size_mm: [10, 10, 6]}
targets_mm:
  - [5, 25, 25]
  - [22, 15, 30]
  - [10, 30, 30]
  - [24, 12, 25]
solver:
  name: snopt
  history: false
seed: 13
