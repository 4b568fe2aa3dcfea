name: nao
title: "Aldebaran NAO H25 V5, upper body"
model: nao.xml
torso: torso
joints:
  - {name: HeadYaw, group: head}
  - {name: HeadPitch, group: head}
  - {name: LShoulderPitch, group: arm}
  - {name: LShoulderRoll, group: arm}
  - {name: LElbowYaw, group: arm}
  - {name: LElbowRoll, group: arm}
  - {name: LWristYaw, group: wrist}
  - {name: LHand, group: hand}
  - {name: RShoulderPitch, group: arm}
  - {name: RShoulderRoll, group: arm}
  - {name: RElbowYaw, group: arm}
  - {name: RElbowRoll, group: arm}
  - {name: RWristYaw, group: wrist}
  - {name: RHand, group: hand}
keypoints: {LS: l_shoulder, LE: l_elbow, LW: l_wrist, RS: r_shoulder, RE: r_elbow, RW: r_wrist}
servo: {velocity_limit: 3.0}
reset_noise: {kind: shared_uniform, scale: 0.05, groups: [head, arm, wrist]}
motions: motions.yaml
provenance: >-
  Joint names, order, origins, axes, limits and link inertials from the public NAO H25 V5 URDF
  (ros-naoqi nao_robot, NaoH25V50); legs, fingers and meshes omitted. The primitive geometry,
  the finger hinge standing for the LHand opening, contact filtering and the reference motions
  are this project's own work.
