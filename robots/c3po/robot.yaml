name: c3po
title: "C-3PO humanoid protocol droid (this project's own design), upper body"
model: c3po.xml
torso: torso
joints:
  - {name: HeadPitch, group: head}
  - {name: HeadYaw, group: head}
  - {name: LShoulderRoll, group: arm}
  - {name: LShoulderPitch, group: arm}
  - {name: LElbowYaw, group: arm}
  - {name: LElbowRoll, group: arm}
  - {name: LWristYaw, group: wrist}
  - {name: LWristPitch, group: wrist}
  - {name: RShoulderRoll, group: arm}
  - {name: RShoulderPitch, group: arm}
  - {name: RElbowYaw, group: arm}
  - {name: RElbowRoll, group: arm}
  - {name: RWristYaw, group: wrist}
  - {name: RWristPitch, group: wrist}
keypoints: {LS: l_shoulder, LE: l_elbow, LW: l_wrist, RS: r_shoulder, RE: r_elbow, RW: r_wrist}
servo: {velocity_limit: 3.141593}
reset_noise: {kind: per_joint_uniform, scale: 0.1745, groups: [arm]}
motions: motions.yaml
provenance: >-
  No public model of C-3PO exists. Joint names, order, axis roles and limits follow the paper
  authors' C-3PO model (README.md; ShoulderRoll about the lateral axis, ShoulderPitch
  about the forward axis, zero pose with the arms out and down); every shape, size and mass,
  the legs, contact filtering and the reference motions are this project's own design.
