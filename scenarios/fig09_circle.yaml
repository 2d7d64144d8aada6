description: >
  Fig. 9b / Fig. 11: the 9-DOF arm traces a circle with and without redundancy
  resolution.  The paper gives no coordinates: this circle is ours -- centre
  (40, 0, 40) mm, radius 15 mm, in the vertical plane x = 40 mm facing the arm
  (40 to 58 mm from the shoulder), 100 waypoints from the top, the last equal to the
  first; the home configuration (ours) has its tip at the first waypoint.
arm:
  modules: 4
  link_lengths_mm: [20]
paths:
  - name: circle
    kind: circle
    centre_mm: [40, 0, 40]
    radius_mm: 15
    normal: [1, 0, 0]
    start_direction: [0, 0, 1]
    waypoints: 100
    home_deg: [0, -22.29, 0, 36.28, 0, 53.8, 0, 38.09, 0]
seed: 9
