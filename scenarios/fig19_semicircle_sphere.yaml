description: >
  Fig. 19: a semicircular path behind a spherical obstacle.  The paper gives no
  coordinates: ours are a sphere of radius 7 mm at (36, 0, 34) mm between the base and
  the path, and the upper half of a circle of radius 12 mm centred at (45, 0, 30) mm in
  the vertical plane x = 45 mm (2 mm behind the sphere's far side), from y = +12 mm
  over the top to y = -12 mm, 50 waypoints; the links pass about 1 mm from the sphere.
  The home configuration (ours) has its tip at the first waypoint.  Constraint
  formulation (exact distances, 0.5 mm clearance) beside the paper's penalty
  formulation (Eq. 9).  (Moving the sphere further up and out, to (38, 0, 40) mm,
  leaves a waypoint near the top of the arc unsolvable from the previous
  configuration: greedy redundancy resolution can steer into a dead end.)
arm:
  modules: 4
  link_lengths_mm: [20]
obstacles:
  - {name: ball, kind: sphere, position_mm: [36, 0, 34], radius_mm: 7}
collision:
  geometry: exact
  clearance_mm: 0.5
paths:
  - name: semicircle_behind_sphere
    kind: semicircle
    centre_mm: [45, 0, 30]
    radius_mm: 12
    normal: [1, 0, 0]
    start_direction: [0, 1, 0]
    waypoints: 50
    home_deg: [14.93, -48.97, 0, 26.47, 0, 62.09, 0, 51.69, 0]
seed: 19
