description: >
  Fig. 17: a rectangular frame, target (20, 15, 13) mm (the paper's) behind it.
  The frame is ours (the paper gives no dimensions): a 2 mm wall in the plane
  x = 10 mm, 120 x 120 mm so the arm cannot reach around it, with a 12 x 12 mm
  window centred at (y, z) = (15, 13) mm.  The base is on one side and the target
  10 mm behind the window on the other: every solution passes through the window.
  The frame is four bars, each with its own bounding box.
arm:
  modules: 4
  link_lengths_mm: [20]
obstacles:
  - {name: frame, kind: frame, position_mm: [10, 15, 13], size_mm: [2, 120, 120], opening_mm: [12, 12]}
targets_mm:
  - [20, 15, 13]
solver:
  name: snopt
  history: false
seed: 17
