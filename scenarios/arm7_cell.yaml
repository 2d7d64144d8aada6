description: >
  A third-party-style 7-DOF arm in a cluttered cell, with every capability the paper's arm has:
  the arm of urdf/arm7_tool.urdf (the D-H table published for the KUKA LBR iiwa 14 R820, its
  datasheet limits, tool point tool0 100 mm beyond the flange) beside a shelf (a box) and a
  ball.  Position targets and 6-D poses among the obstacles (the constraint formulation on the
  model's own collision geometry, exact shapes, 10 mm clearance, self-collision on), ten-start
  multi-start per target (distinct collision-free solutions, each through the one
  acceptance), and a straight path that holds the tool pointing down (redundancy resolution,
  Eqs. 7-8), verified at and between waypoints.  Run a reach map on it with
  `hyperik reach scenarios/arm7_cell.yaml --step-mm 150`.
arm:
  model: ../urdf/arm7_tool.urdf
  tip_frame: tool0
obstacles:
  - {name: shelf, kind: box, position_mm: [650, 0, 300], size_mm: [300, 600, 40]}
  - {name: ball, kind: sphere, position_mm: [300, -350, 700], radius_mm: 90}
collision:
  geometry: exact
  clearance_mm: 10
targets_mm:
  - [600, 100, 450]
  - [400, 300, 600]
  - [650, 0, 250]
poses:
  - {position_mm: [550, -150, 450], rpy_deg: [180, 0, 90], orientation_tolerance_deg: 0.1}
  - {position_mm: [274.3, 771.0, 938.0], rpy_deg: [-51.3, 9.1, 13.7]}
multistart:
  kind: multistart
  starts: 10
paths:
  - name: over_the_shelf
    kind: line
    points_mm: [[550, -200, 500], [550, 200, 500]]
    waypoints: 20
    orientation: {rpy_deg: [180, 0, 150], tolerance_deg: 1.0}
    baseline: false
    whole_path: false
    penalty_method: false
    home_deg: [-20.34, 19.42, -2.04, -74.9, 0.68, 85.68, 7.68]
solver:
  name: snopt
seed: 5
