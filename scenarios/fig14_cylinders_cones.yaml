description: >
  Fig. 14: cylinders and cones, targets (50, 20, 30), (50, 15, 20), (46, 22, 30) mm
  (far out along +x, 55 mm from the shoulder).  Positions are ours (the paper gives
  none): two vertical posts stand between the base and the targets, a horizontal
  beam (a cylinder turned 90 deg about x) runs over them at z = 42 mm, and two
  cones rise from the floor under and behind the targets, so the arm must pass
  between the posts and under the beam.  Links are the paper's 20 points each.
arm:
  modules: 4
  link_lengths_mm: [20]
obstacles:
  - {name: post_a, kind: cylinder, position_mm: [32, 8, 20], radius_mm: 4, height_mm: 40}
  - {name: post_b, kind: cylinder, position_mm: [30, 30, 20], radius_mm: 4, height_mm: 40}
  - {name: beam, kind: cylinder, position_mm: [42, 18, 42], rpy_deg: [90, 0, 0], radius_mm: 3, height_mm: 40}
  - {name: cone_a, kind: cone, position_mm: [44, 20, 0], radius_mm: 8, height_mm: 14}
  - {name: cone_b, kind: cone, position_mm: [58, 16, 0], radius_mm: 6, height_mm: 30}
targets_mm:
  - [50, 20, 30]
  - [50, 15, 20]
  - [46, 22, 30]
solver:
  name: snopt
  history: false
seed: 14
