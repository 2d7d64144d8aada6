description: >
  Bring your own arm: the 13-DOF snake of urdf/snake_revolute_pairs.urdf (a base yaw, then
  six universal joints written as revolute pitch/yaw pairs, links of 30 to 14 mm, limits
  +-90 deg from the file), tip frame tool0.  Two position targets, then four 6-D poses
  (position and roll-pitch-yaw of tool0, made by forward kinematics at random configurations
  inside the limits and rounded), each solved by SNOPT with a position constraint and an
  orientation constraint (theta_bound = orientation_tolerance_deg), polished by Gauss-Newton
  on the 6 x 13 Jacobian and verified from the returned joints in both errors.
arm:
  model: ../urdf/snake_revolute_pairs.urdf
  tip_frame: tool0
targets_mm:
  - [80, 30, 20]
  - [40, -60, -30]
poses:
  - {position_mm: [76.2, 2.9, -65.6], rpy_deg: [-53.3, 36.1, -72.9]}
  - {position_mm: [93.5, 37.7, -36.8], rpy_deg: [6.0, 20.6, -10.3]}
  - {position_mm: [105.5, -10.4, -4.1], rpy_deg: [-102.2, -50.4, 66.5]}
  - {position_mm: [59.8, 56.6, 23.3], rpy_deg: [-31.7, -11.4, 132.7], orientation_tolerance_deg: 0.1}
solver:
  name: snopt
  history: false
seed: 11
