<!-- SoftBank Robotics Pepper 1.8a, upper body. Kinematics from the public Pepper URDF
     (pepper_robot, JulietteY20MP): joint origins, axes and limits; link inertials copied from it.
     Geometry is this project's own primitive approximation; the lower body is a fixed cone of
     cylinders. See README.md. -->
<mujoco model="pepper">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.0025" integrator="implicitfast"/>

  <default>
    <joint type="hinge" limited="true" damping="0.1" armature="0.01"/>
    <geom contype="0" conaffinity="0" group="1" density="0"/>
    <site group="4" rgba="1 0.2 0.2 1"/>
    <default class="visual">
      <geom contype="0" conaffinity="0" group="1"/>
    </default>
    <!-- Self-collision pairs that mean something: forearm and hand against torso, hips and head. -->
    <default class="body">
      <geom contype="1" conaffinity="0" group="1"/>
    </default>
    <default class="arm">
      <geom contype="2" conaffinity="1" group="1"/>
    </default>
  </default>

  <asset>
    <material name="white" rgba="0.95 0.95 0.94 1" specular="0.5" shininess="0.6"/>
    <material name="grey" rgba="0.55 0.57 0.6 1" specular="0.3"/>
    <material name="dark" rgba="0.1 0.1 0.12 1" specular="0.6"/>
    <material name="screen" rgba="0.15 0.25 0.4 1" emission="0.3"/>
    <material name="eye" rgba="0.3 0.7 1.0 1" emission="0.7"/>
  </asset>

  <worldbody>
    <!-- The torso frame is the URDF torso link, 0.820 m above the floor at zero leg pose. -->
    <body name="torso" pos="0 0 0.82">
      <inertial pos="0.00322 0 -0.01029" mass="3.99533" fullinertia="0.0452761 0.0432702 0.0258881 0 0.00499091 -0.000266886"/>
      <geom name="chest" class="body" type="ellipsoid" pos="-0.035 0 0.03" size="0.085 0.115 0.105" material="white"/>
      <geom name="collar" class="visual" type="cylinder" fromto="-0.038 0 0.12 -0.038 0 0.17" size="0.04" material="grey"/>
      <geom name="tablet" class="visual" type="box" pos="0.07 0 0.04" quat="0.995004 0 -0.0998334 0" size="0.008 0.125 0.088" material="dark"/>
      <geom name="tablet_screen" class="visual" type="box" pos="0.078 0 0.04" quat="0.995004 0 -0.0998334 0" size="0.002 0.11 0.075" material="screen"/>
      <geom name="waist" class="body" type="ellipsoid" pos="-0.02 0 -0.1" size="0.075 0.09 0.07" material="white"/>
      <!-- Lower body: HipRoll, HipPitch and KneePitch fixed at zero, for looks and as a contact
           surface for the hands. -->
      <geom name="hip" class="body" type="cylinder" fromto="-0.01 0 -0.14 -0.01 0 -0.3" size="0.082" material="white"/>
      <geom name="knee" class="body" type="cylinder" fromto="-0.01 0 -0.3 -0.01 0 -0.44" size="0.105" material="white"/>
      <geom name="knee_ring" class="visual" type="cylinder" fromto="-0.01 0 -0.44 -0.01 0 -0.455" size="0.11" material="grey"/>
      <geom name="shin" class="body" type="cylinder" fromto="-0.02 0 -0.455 -0.02 0 -0.6" size="0.14" material="white"/>
      <geom name="base" class="body" type="cylinder" fromto="-0.03 0 -0.6 -0.03 0 -0.74" size="0.18" material="white"/>
      <geom name="skirt" class="visual" type="cylinder" fromto="-0.03 0 -0.74 -0.03 0 -0.8" size="0.235" material="grey"/>

      <body name="Neck" pos="-0.038 0 0.1699">
        <inertial pos="-0.00207 0 -0.02636" mass="0.27391" fullinertia="0.000343501 0.000493898 0.000215252 0 -1.88563e-05 2.09863e-06"/>
        <joint name="HeadYaw" axis="0 0 1" range="-2.08567 2.08567"/>
        <body name="Head">
          <inertial pos="0.00312 0 0.11152" mass="1.51893" fullinertia="0.00597209 0.0059054 0.00570374 0 0.000125138 4.3428e-07"/>
          <joint name="HeadPitch" axis="0 1 0" range="-0.706858 0.637045"/>
          <geom name="head" class="body" type="sphere" pos="0.005 0 0.115" size="0.1" material="white"/>
          <geom name="face" class="visual" type="ellipsoid" pos="0.045 0 0.105" size="0.065 0.075 0.07" material="white"/>
          <geom name="l_eye" class="visual" type="cylinder" fromto="0.096 0.035 0.12 0.102 0.035 0.12" size="0.017" material="eye"/>
          <geom name="r_eye" class="visual" type="cylinder" fromto="0.096 -0.035 0.12 0.102 -0.035 0.12" size="0.017" material="eye"/>
          <geom name="mouth" class="visual" type="box" pos="0.1 0 0.07" size="0.003 0.012 0.003" material="grey"/>
          <geom name="l_ear" class="visual" type="cylinder" fromto="0 0.09 0.12 0 0.105 0.12" size="0.04" material="grey"/>
          <geom name="r_ear" class="visual" type="cylinder" fromto="0 -0.09 0.12 0 -0.105 0.12" size="0.04" material="grey"/>
        </body>
      </body>

    <body name="LShoulder" pos="-0.057 0.14974 0.08682">
      <inertial pos="0.00018 -0.01856 0.00099" mass="0.3125" fullinertia="0.000361198 0.000137229 0.000399194 -1.98347e-06 6.35907e-07 -5.68878e-06"/>
      <joint name="LShoulderPitch" axis="0 1 0" range="-2.08567 2.08567"/>
      <site name="l_shoulder" size="0.01"/>
      <geom name="l_shoulder_cap" class="visual" type="sphere" size="0.048" material="white"/>
      <body name="LBicep">
        <inertial pos="0.08151 0.01284 -0.01017" mass="0.50527" fullinertia="0.000500872 0.00126284 0.00115718 -3.55918e-05 8.51263e-05 9.06813e-06"/>
        <joint name="LShoulderRoll" axis="0 0 1" range="0.00872665 1.56207"/>
        <geom name="l_upper_arm" class="visual" type="capsule" fromto="0.03 0.004 0 0.15 0.014 0" size="0.042" material="white"/>
        <body name="LElbow" pos="0.1812 0.015 0.00013" quat="0.996917 0 -0.0784588 0">
          <inertial pos="-0.02297 -0.00019 0.00119" mass="0.27495" fullinertia="0.000122971 0.000331766 0.000303047 9.86024e-07 -2.55838e-05 -1.98925e-06"/>
          <joint name="LElbowYaw" axis="1 0 0" range="-2.08567 2.08567"/>
          <geom name="l_elbow_cap" class="visual" type="sphere" size="0.036" material="grey"/>
          <body name="LForeArm">
            <inertial pos="0.0593 0.00271 -0.01014" mass="0.16579" fullinertia="0.00156513 0.00173219 0.000273081 1.47517e-05 -6.05746e-05 -1.7619e-07"/>
            <joint name="LElbowRoll" axis="0 0 1" range="-1.56207 -0.00872665"/>
            <site name="l_elbow" size="0.01"/>
            <geom name="l_forearm" class="arm" type="capsule" fromto="0.045 0 0 0.125 0 0" size="0.034" material="white"/>
            <body name="l_wrist" pos="0.15 0 0">
              <inertial pos="0.03536 -0.00072 -0.00207" mass="0.27555" fullinertia="0.000151643 0.000431099 0.000456172 1.06629e-05 2.89509e-06 -3.13715e-06"/>
              <joint name="LWristYaw" axis="1 0 0" range="-1.82387 1.82387"/>
              <site name="l_wrist" size="0.01"/>
              <geom name="l_wrist_ring" class="visual" type="cylinder" fromto="-0.01 0 0 0.012 0 0" size="0.03" material="grey"/>
              <geom name="l_palm" class="arm" type="ellipsoid" pos="0.05 0 -0.003" size="0.04 0.02 0.035" material="white"/>
              <body name="l_fingers" pos="0.08 0 -0.004" quat="0.939373 0 0 -0.342898">
                <inertial pos="0.02 0 0" mass="0.03" diaginertia="5e-6 5e-6 5e-6"/>
                <joint name="LHand" axis="0 0 1" range="0.02 0.98" damping="0.01" armature="0.001"/>
                <geom name="l_fingers" class="visual" type="box" pos="0.022 0 0" size="0.022 0.012 0.03" material="white"/>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>

    <body name="RShoulder" pos="-0.057 -0.14974 0.08682">
      <inertial pos="0.00018 0.01856 0.00099" mass="0.3125" fullinertia="0.000361198 0.000137229 0.000399194 1.98347e-06 6.35907e-07 5.68878e-06"/>
      <joint name="RShoulderPitch" axis="0 1 0" range="-2.08567 2.08567"/>
      <site name="r_shoulder" size="0.01"/>
      <geom name="r_shoulder_cap" class="visual" type="sphere" size="0.048" material="white"/>
      <body name="RBicep">
        <inertial pos="0.08151 -0.01284 -0.01017" mass="0.50527" fullinertia="0.000500872 0.00126284 0.00115718 3.55918e-05 8.51263e-05 -9.06813e-06"/>
        <joint name="RShoulderRoll" axis="0 0 1" range="-1.56207 -0.00872665"/>
        <geom name="r_upper_arm" class="visual" type="capsule" fromto="0.03 -0.004 0 0.15 -0.014 0" size="0.042" material="white"/>
        <body name="RElbow" pos="0.1812 -0.015 0.00013" quat="0.996917 0 -0.0784588 0">
          <inertial pos="-0.02297 0.00019 0.00119" mass="0.27495" fullinertia="0.000122971 0.000331766 0.000303047 -9.86024e-07 -2.55838e-05 1.98925e-06"/>
          <joint name="RElbowYaw" axis="1 0 0" range="-2.08567 2.08567"/>
          <geom name="r_elbow_cap" class="visual" type="sphere" size="0.036" material="grey"/>
          <body name="RForeArm">
            <inertial pos="0.0593 -0.00271 -0.01014" mass="0.16579" fullinertia="0.00156513 0.00173219 0.000273081 -1.47517e-05 -6.05746e-05 1.7619e-07"/>
            <joint name="RElbowRoll" axis="0 0 1" range="0.00872665 1.56207"/>
            <site name="r_elbow" size="0.01"/>
            <geom name="r_forearm" class="arm" type="capsule" fromto="0.045 0 0 0.125 0 0" size="0.034" material="white"/>
            <body name="r_wrist" pos="0.15 0 0">
              <inertial pos="0.03536 0.00072 -0.00207" mass="0.27555" fullinertia="0.000151643 0.000431099 0.000456172 -1.06629e-05 2.89509e-06 3.13715e-06"/>
              <joint name="RWristYaw" axis="1 0 0" range="-1.82387 1.82387"/>
              <site name="r_wrist" size="0.01"/>
              <geom name="r_wrist_ring" class="visual" type="cylinder" fromto="-0.01 0 0 0.012 0 0" size="0.03" material="grey"/>
              <geom name="r_palm" class="arm" type="ellipsoid" pos="0.05 0 -0.003" size="0.04 0.02 0.035" material="white"/>
              <body name="r_fingers" pos="0.08 0 -0.004" quat="0.939373 0 0 0.342898">
                <inertial pos="0.02 0 0" mass="0.03" diaginertia="5e-6 5e-6 5e-6"/>
                <joint name="RHand" axis="0 0 -1" range="0.02 0.98" damping="0.01" armature="0.001"/>
                <geom name="r_fingers" class="visual" type="box" pos="0.022 0 0" size="0.022 0.012 0.03" material="white"/>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
    </body>
  </worldbody>
</mujoco>
