description: >
  Fig. 9a / Fig. 10: the paper's 9-DOF arm (five 20 mm links, shoulder at (0, 0, 20) mm,
  reach 80 mm from the shoulder) traces a straight line with redundancy resolution
  (Eqs. 7-8, SQP) and without it (plain IK from a fresh random start per waypoint).
  The paper gives no coordinates: this line, from (45, -25, 25) to (45, 25, 45) mm in
  front of the arm (52 to 55 mm from the shoulder), is ours, with 100 waypoints; the
  home configuration is ours too, a bent posture whose tip is at the line's start.
arm:
  modules: 4
  link_lengths_mm: [20]
paths:
  - name: line
    kind: line
    points_mm: [[45, -25, 25], [45, 25, 45]]
    waypoints: 100
    home_deg: [-29.05, -51.11, 0, 23.76, 0, 57.83, 0, 48.22, 0]
seed: 9
