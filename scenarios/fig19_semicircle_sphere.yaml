description: >
  Fig. 19: a semicircular path behind a spherical obstacle.  The paper gives no
  coordinates: ours are a sphere of radius 7 mm at (30, 0, 30) mm between the base and
  the path, and the upper half of a circle of radius 12 mm centred at (45, 0, 30) mm in
  the vertical plane x = 45 mm (8 mm behind the sphere's far side), from y = +12 mm
  over the top to y = -12 mm, 50 waypoints; the home configuration (ours) has its tip
  at the first waypoint.  Constraint formulation (exact distances, 0.5 mm clearance)
  beside the paper's penalty formulation (Eq. 9).
arm:
  modules: 4
  link_lengths_mm: [20]
obstacles:
  - {name: ball, type: sphere, position_mm: [30, 0, 30], radius_mm: 7}
collision:
  geometry: exact
  clearance_mm: 0.5
paths:
  - name: semicircle_behind_sphere
    type: semicircle
    centre_mm: [45, 0, 30]
    radius_mm: 12
    normal: [1, 0, 0]
    start_direction: [0, 1, 0]
    waypoints: 50
    home_deg: [14.93, -48.97, 0, 26.47, 0, 62.09, 0, 51.69, 0]
seed: 19
