# Tasks of hyperik place for scenarios/reach_shelf.yaml (world frame, mm):
#   hyperik place reach_shelf --tasks tasks/reach_shelf.yaml --base-region-mm -20 20 -20 20 0 0 --step-mm 20 --yaw-deg 0 90
# Two points above the plate, one under it reached from the side (the tool axis within
# approach_angle_deg of +x).  See drake_hyperik/reach/place.py.
approach_angle_deg: 20
tasks:
  - position_mm: [40, 0, 60]
  - position_mm: [50, 15, 58]
  - position_mm: [30, -10, 30]
    approach_axis: [1, 0, 0]
