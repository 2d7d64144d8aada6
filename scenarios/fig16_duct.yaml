description: >
  Fig. 16: a duct-shaped obstacle, the target inside it.  The paper gives neither
  the duct nor the target; ours: a rectangular tube along +x from x = 30 to 60 mm,
  outer 16 x 16 mm, 2 mm walls (a 12 x 12 mm passage centred at y = 0, z = 30 mm),
  and the target (52, 0, 30) mm 22 mm deep inside it, so the last link must enter
  along the passage (its 2 mm radius leaves 4 mm of play each side).  Each wall
  has its own bounding box.
arm:
  modules: 4
  link_lengths_mm: [20]
obstacles:
  - {name: duct, kind: duct, position_mm: [45, 0, 30], size_mm: [30, 16, 16], wall_mm: 2}
targets_mm:
  - [52, 0, 30]
solver:
  name: snopt
  history: false
seed: 16
