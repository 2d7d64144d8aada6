description: >
  A hyper-redundant snake written as URDF, with every capability the paper's arm has: the
  13-DOF snake of urdf/snake_revolute_pairs.urdf (base yaw, then six universal joints written
  as revolute pitch/yaw pairs, joint limits +-90 deg, link cylinders of 4 mm radius) between a
  ball and a post.  Position targets and a 6-D pose among the obstacles (exact shapes, 0.5 mm
  clearance, self-collision on), a global search per target (distinct collision-free
  solutions), and a semicircle around the ball with redundancy resolution (Eqs. 7-8) that
  keeps the tool within 60 deg of the world's -z axis, verified at and between waypoints.
  Run a reach map on it with `hyperik reach scenarios/snake_cell.yaml --step-mm 25`.
arm:
  model: ../urdf/snake_revolute_pairs.urdf
  tip_frame: tool0
obstacles:
  - {name: ball, kind: sphere, position_mm: [60, 20, 0], radius_mm: 15}
  - {name: post, kind: cylinder, position_mm: [40, -40, 0], radius_mm: 6, height_mm: 80}
collision:
  geometry: exact
  clearance_mm: 0.5
targets_mm:
  - [90, 20, 10]
  - [60, -40, 30]
poses:
  - {position_mm: [93.5, 37.7, -36.8], rpy_deg: [6.0, 20.6, -10.3]}
multistart:
  kind: global
  starts: 10
paths:
  - name: round_the_ball
    kind: semicircle
    centre_mm: [60, 20, 0]
    radius_mm: 30
    normal: [0, 0, 1]
    waypoints: 20
    approach_axis: [0, 0, -1]
    approach_angle_deg: 60
    baseline: false
    whole_path: false
    penalty_method: false
solver:
  name: snopt
seed: 3
