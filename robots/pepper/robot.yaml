name: pepper
title: "SoftBank Robotics Pepper 1.8a, upper body"
model: pepper.xml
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
  Joint names, order, origins (including the -0.157 rad pitch offset of ElbowYaw), axes, limits
  and link inertials from the public Pepper 1.8a URDF (ros-naoqi pepper_robot, JulietteY20MP);
  hip, knee, wheels, fingers and meshes omitted. The primitive geometry (the cone of cylinders
  standing for the lower body), the finger hinge standing for the LHand opening, contact
  filtering and the reference motions are this project's own work.
