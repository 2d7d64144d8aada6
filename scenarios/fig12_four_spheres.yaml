description: >
  Fig. 12b: the target (14, 14, 14) mm among four spheres.  Obstacle positions are
  ours (the paper gives none): the three spheres of Fig. 12a (13 mm above the
  target and 13 mm beyond it along +x and +y, radius 7.5 mm) and a fourth 13 mm
  below it, so the target is boxed in on four sides and the arm must thread in
  from the base's side between them.
arm:
  modules: 4
  link_lengths_mm: [20]
obstacles:
  - {name: above, kind: sphere, position_mm: [14, 14, 27], radius_mm: 7.5}
  - {name: beyond_x, kind: sphere, position_mm: [27, 14, 14], radius_mm: 7.5}
  - {name: beyond_y, kind: sphere, position_mm: [14, 27, 14], radius_mm: 7.5}
  - {name: below, kind: sphere, position_mm: [14, 14, 1], radius_mm: 7.5}
targets_mm:
  - [14, 14, 14]
solver:
  name: snopt
  history: false
seed: 12
