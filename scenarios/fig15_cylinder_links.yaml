description: >
  Fig. 15: the scene of Fig. 14 (two posts, a beam, two cones; positions ours, the
  paper gives none) with the links modelled as cylinders of radius 2 mm for the
  penalty method: circles of 8 surface points around each of the 20 axis points
  of a link (Sect. 3.3).  Targets (35, 20, 30) and (46, 22, 30) mm, the first one
  right between the posts.  The constraint formulation and the verification use
  the links' cylinders in every scene.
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
  - [35, 20, 30]
  - [46, 22, 30]
collision:
  link_model: cylinder
  points_per_mm: 1.0
  circle_points: 8
solver:
  name: snopt
  history: false
seed: 15
