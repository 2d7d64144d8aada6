description: >
  Bring your own arm into clutter: the 13-DOF snake of urdf/snake_revolute_pairs.urdf among a
  sphere and a post.  The constraint formulation on the model's own collision geometry (its
  link cylinders) and the obstacles' exact shapes: a position constraint (and, for the pose,
  an orientation constraint) and a least distance of collision.clearance_mm between the arm
  and the obstacles, solved by SNOPT, then verified from the returned joints by Drake FK and by
  exact SceneGraph signed distances on a separately built plant.  The last target lies inside
  the sphere: reported infeasible, declared so in `expect`, and the run goes on (exit 0).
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
  - [60, 20, 0]
poses:
  - {position_mm: [93.5, 37.7, -36.8], rpy_deg: [6.0, 20.6, -10.3]}
solver:
  name: snopt
  history: false
seed: 3
expect:
  - {target: 2, outcome: infeasible, why: inside the ball on purpose}
