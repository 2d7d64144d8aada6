description: >
  A path that holds the tool's orientation: the 7-DOF arm of urdf/arm7_tool.urdf (the D-H
  table published for the KUKA LBR iiwa 14 R820, its datasheet limits; tool point tool0,
  100 mm beyond the flange) moves tool0 along a 400 mm straight line at z = 500 mm with the
  tool pointing straight down (roll 180 deg), within 1 deg, past a sphere of radius 60 mm
  where the elbow would otherwise swing.  Redundancy resolution (Eqs. 7-8, SQP) with
  Drake's orientation constraint and the minimum-distance constraint (exact shapes, 5 mm
  clearance) at every waypoint; verified from the returned joints by Drake FK at every
  waypoint and at samples between them (orientation error, deviation from the line,
  exact clearance).  The baseline, the whole-path program and the penalty method hold the
  position only, so they are off (a held orientation is refused with them).
arm:
  model: ../urdf/arm7_tool.urdf
  tip_frame: tool0
obstacles:
  - {name: ball, kind: sphere, position_mm: [110, 20, 880], radius_mm: 60}
collision:
  geometry: exact
  clearance_mm: 5
paths:
  - name: line_tool_down
    kind: line
    points_mm: [[500, -200, 500], [500, 200, 500]]
    waypoints: 40
    orientation: {rpy_deg: [180, 0, 150], tolerance_deg: 1.0}
    baseline: false
    whole_path: false
    penalty_method: false
    home_deg: [-20.34, 19.42, -2.04, -74.9, 0.68, 85.68, 7.68]
seed: 11
