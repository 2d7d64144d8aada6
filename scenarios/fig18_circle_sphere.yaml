description: >
  Fig. 18: a circular path around a spherical obstacle, redundancy resolution with the
  constraint formulation (exact distances, 0.5 mm clearance) beside the paper's penalty
  formulation (Eq. 9, 1000 per link point inside the sphere's bounding box).  The paper
  gives no coordinates: ours are a sphere of radius 7 mm at (38, 0, 30) mm and a
  horizontal circle of radius 13 mm about its centre (6 mm from its surface), 60
  waypoints starting on the side facing the arm, so the far half of the circle lies
  behind the sphere as seen from the base; the home configuration (ours) has its tip
  at the first waypoint.
arm:
  modules: 4
  link_lengths_mm: [20]
obstacles:
  - {name: ball, kind: sphere, position_mm: [38, 0, 30], radius_mm: 7}
collision:
  geometry: exact
  clearance_mm: 0.5
paths:
  - name: circle_around_sphere
    kind: circle
    centre_mm: [38, 0, 30]
    radius_mm: 13
    normal: [0, 0, 1]
    start_direction: [-1, 0, 0]
    waypoints: 60
    home_deg: [0, 46.59, 0, 86.54, 0, 151.14, 0, 76.47, 0]
seed: 18
