description: >
  Bring your own arm: the 7-DOF redundant arm of urdf/arm7_tool.urdf (the D-H table published
  for the KUKA LBR iiwa 14 R820, its datasheet limits), the tool point 100 mm beyond the
  flange (frame tool0).  Four 6-D poses of tool0 (made by forward kinematics at random
  configurations inside the limits and rounded), solved by SNOPT as a position constraint and
  an orientation constraint, polished and verified from the returned joints: position error
  (mm) and orientation error (deg), both within tolerance, and every joint within its limits.
arm:
  model: ../urdf/arm7_tool.urdf
  tip_frame: tool0
targets_mm:
  - [400, 300, 600]
poses:
  - {position_mm: [602.1, 625.3, 471.0], rpy_deg: [-137.0, -5.6, -21.6]}
  - {position_mm: [274.3, 771.0, 938.0], rpy_deg: [-51.3, 9.1, 13.7]}
  - {position_mm: [70.3, -188.9, 1261.5], rpy_deg: [-28.4, 4.6, 56.8]}
  - {position_mm: [-473.2, -350.6, 1024.8], rpy_deg: [61.1, 15.5, -72.4]}
solver:
  name: snopt
seed: 7
