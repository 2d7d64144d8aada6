description: >
  Fig. 20: a semicircular path in a closed chamber with a sphere resting on a support,
  as in welding or painting.  The paper gives no coordinates: ours are a chamber of
  inner size 130 x 130 x 70 mm (walls and roof 3 mm thick) around the arm, a sphere of
  radius 8 mm at (40, 0, 25) mm on a column of radius 3 mm from the floor, and the upper
  half of a circle of radius 14 mm about the sphere's centre in the plane y = 0, from
  (54, 0, 25) over the top to (26, 0, 25) mm (6 mm above the sphere, 31 mm below the
  roof), 40 waypoints; the home configuration (ours) has its tip at the first waypoint.
  The roof keeps the arm from standing up, so it must bend over the sphere.
arm:
  modules: 4
  link_lengths_mm: [20]
obstacles:
  - name: chamber
    kind: chamber
    position_mm: [0, 0, 0]
    size_mm: [130, 130, 70]
    wall_mm: 3
    radius_mm: 8
    sphere_offset_mm: [40, 0, 25]
    column_radius_mm: 3
collision:
  geometry: exact
  clearance_mm: 0.5
paths:
  - name: semicircle_over_sphere
    kind: semicircle
    centre_mm: [40, 0, 25]
    radius_mm: 14
    normal: [0, -1, 0]
    start_direction: [1, 0, 0]
    waypoints: 40
    home_deg: [0, 19.28, 0, 6.09, 0, 4.04, 0, -120.47, 0]
seed: 20
