name: baxter
title: "Rethink Robotics Baxter, two 7-DoF arms"
model: baxter.xml
torso: torso
joints:
  - {name: left_s0, group: arm, velocity: 1.5}
  - {name: left_s1, group: arm, velocity: 1.5}
  - {name: left_e0, group: arm, velocity: 1.5}
  - {name: left_e1, group: arm, velocity: 1.5}
  - {name: left_w0, group: arm, velocity: 4.0}
  - {name: left_w1, group: arm, velocity: 4.0}
  - {name: left_w2, group: arm, velocity: 4.0}
  - {name: right_s0, group: arm, velocity: 1.5}
  - {name: right_s1, group: arm, velocity: 1.5}
  - {name: right_e0, group: arm, velocity: 1.5}
  - {name: right_e1, group: arm, velocity: 1.5}
  - {name: right_w0, group: arm, velocity: 4.0}
  - {name: right_w1, group: arm, velocity: 4.0}
  - {name: right_w2, group: arm, velocity: 4.0}
keypoints: {LS: left_shoulder, LE: left_elbow, LW: left_wrist, RS: right_shoulder, RE: right_elbow, RW: right_wrist}
servo: {velocity_limit: 1.5}
reset_noise: {kind: per_joint_uniform, scale: 0.1745, groups: [arm]}
motions: motions.yaml
provenance: >-
  Joint names, order, origins, axes, limits, velocity limits and link inertials from the public
  Baxter URDF (RethinkRobotics baxter_common, baxter_description); real size. The head pan
  joint, the grippers' fingers and all meshes are omitted. The primitive geometry, the pedestal,
  contact filtering and the reference motions are this project's own work.
