description: >
  Fig. 12a: the paper's 9-DOF arm (five 20 mm links) reaching (14, 14, 14) mm among
  three spheres.  The paper gives no obstacle positions; these are ours: three
  spheres of radius 7.5 mm, 13 mm above the target and 13 mm beyond it along +x
  and +y, so that the arm has to come at the target from the base's side and
  below the sphere that sits over it -- many obstacle-free IK solutions (a
  tip arriving from above or from the far side) collide.  Penalty method: Eq. (6)
  with the links as 20 points each; constraint formulation: the spheres'
  bounding boxes with a 0.5 mm clearance.
arm:
  modules: 4
  link_lengths_mm: [20]
obstacles:
  - {name: above, kind: sphere, position_mm: [14, 14, 27], radius_mm: 7.5}
  - {name: beyond_x, kind: sphere, position_mm: [27, 14, 14], radius_mm: 7.5}
  - {name: beyond_y, kind: sphere, position_mm: [14, 27, 14], radius_mm: 7.5}
targets_mm:
  - [14, 14, 14]
solver:
  name: snopt
  history: false
seed: 12
