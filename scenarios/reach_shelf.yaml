description: >
  A reachability map's scene (hyperik reach, tutorial 05): the paper's 9-DOF arm (five
  20 mm links) beside a shelf -- a 4 mm plate 60 mm x 80 mm, its underside 43 mm above
  the base, reaching from x = 10 mm to x = 70 mm -- with a 6 mm ball resting on it and a
  post standing under its far edge.  Points above the plate's far half are within reach
  but the arm must come round the plate's near edge to get there; points in the plate,
  the ball and the post are infeasible.  Ours, not the paper's.
arm:
  modules: 4
  link_lengths_mm: [20]
obstacles:
  - {name: shelf, kind: box, position_mm: [40, 0, 45], size_mm: [60, 80, 4]}
  - {name: ball, kind: sphere, position_mm: [35, 15, 53], radius_mm: 6}
  - {name: post, kind: cylinder, position_mm: [55, -20, 21.5], radius_mm: 4, height_mm: 43}
targets_mm:
  - [40, 0, 60]
  - [30, 0, 30]
solver:
  name: snopt
  history: false
seed: 5
