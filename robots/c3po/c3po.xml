<!-- C-3PO, a humanoid protocol droid of about 1.7 m, upper body on fixed legs. No public model
     of this robot exists: the whole model (shapes, sizes, masses) is this project's own design,
     with the kinematics of the paper authors' C-3PO robot (their joint names, axes and limits; zero pose with the
     arms out and down). See README.md. -->
<mujoco model="c3po">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.0025" integrator="implicitfast"/>

  <default>
    <joint type="hinge" limited="true" damping="0.5" armature="0.05"/>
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
    <material name="gold" rgba="0.86 0.66 0.22 1" specular="0.9" shininess="0.85" reflectance="0.05"/>
    <material name="silver" rgba="0.66 0.67 0.7 1" specular="0.8" shininess="0.7"/>
    <material name="wire" rgba="0.55 0.2 0.12 1" specular="0.3"/>
    <material name="dark" rgba="0.15 0.13 0.1 1"/>
    <material name="eye" rgba="1.0 0.85 0.3 1" emission="0.8"/>
  </asset>

  <worldbody>
    <!-- Torso frame at the waist, 1.0 m above the floor. -->
    <body name="torso" pos="0 0 1.0">
      <inertial pos="0 0 0.2" mass="20" diaginertia="0.6 0.5 0.3"/>
      <geom name="chest" class="body" type="ellipsoid" pos="-0.01 0 0.29" size="0.12 0.16 0.15" material="gold"/>
      <geom name="chest_plate" class="visual" type="box" pos="0.1 0 0.3" size="0.02 0.06 0.05" material="silver"/>
      <geom name="chest_light" class="visual" type="sphere" pos="0.118 0.03 0.29" size="0.01" material="eye"/>
      <geom name="collar" class="visual" type="cylinder" fromto="-0.01 0 0.38 -0.01 0 0.46" size="0.085" material="gold"/>
      <geom name="midriff" class="body" type="cylinder" fromto="-0.01 0 0.06 -0.01 0 0.18" size="0.095" material="silver"/>
      <geom name="wire_l" class="visual" type="capsule" fromto="0.075 0.03 0.07 0.075 0.03 0.17" size="0.012" material="wire"/>
      <geom name="wire_r" class="visual" type="capsule" fromto="0.075 -0.03 0.07 0.075 -0.03 0.17" size="0.012" material="wire"/>
      <geom name="pelvis" class="body" type="box" pos="-0.01 0 -0.01" size="0.11 0.15 0.07" material="gold"/>
      <!-- Legs: fixed, for looks only (no joints, no contacts). -->
      <geom name="l_thigh" class="visual" type="capsule" fromto="0 0.09 -0.1 0 0.09 -0.46" size="0.065" material="gold"/>
      <geom name="l_knee" class="visual" type="sphere" pos="0.01 0.09 -0.5" size="0.06" material="silver"/>
      <geom name="l_shin" class="visual" type="capsule" fromto="0 0.09 -0.56 0 0.09 -0.9" size="0.058" material="gold"/>
      <geom name="l_foot" class="visual" type="box" pos="0.05 0.09 -0.97" size="0.13 0.06 0.03" material="gold"/>
      <geom name="r_thigh" class="visual" type="capsule" fromto="0 -0.09 -0.1 0 -0.09 -0.46" size="0.065" material="gold"/>
      <geom name="r_knee" class="visual" type="sphere" pos="0.01 -0.09 -0.5" size="0.06" material="silver"/>
      <geom name="r_shin" class="visual" type="capsule" fromto="0 -0.09 -0.56 0 -0.09 -0.9" size="0.058" material="gold"/>
      <geom name="r_foot" class="visual" type="box" pos="0.05 -0.09 -0.97" size="0.13 0.06 0.03" material="gold"/>

      <body name="Neck" pos="0 0 0.5">
        <inertial pos="0 0 0.02" mass="0.5" diaginertia="1e-3 1e-3 1e-3"/>
        <joint name="HeadYaw" axis="0 0 1" range="-1.745329 1.745329"/>
        <geom name="neck" class="visual" type="cylinder" fromto="0 0 -0.04 0 0 0.05" size="0.04" material="silver"/>
        <body name="Head">
          <inertial pos="0.01 0 0.11" mass="3.0" diaginertia="0.015 0.015 0.012"/>
          <joint name="HeadPitch" axis="0 1 0" range="-1.047198 1.047198"/>
          <geom name="head" class="body" type="ellipsoid" pos="0.01 0 0.11" size="0.095 0.085 0.115" material="gold"/>
          <geom name="brow" class="visual" type="box" pos="0.08 0 0.145" size="0.02 0.07 0.012" material="gold"/>
          <geom name="l_eye" class="visual" type="sphere" pos="0.085 0.035 0.12" size="0.019" material="eye"/>
          <geom name="r_eye" class="visual" type="sphere" pos="0.085 -0.035 0.12" size="0.019" material="eye"/>
          <geom name="mouth" class="visual" type="box" pos="0.092 0 0.06" size="0.01 0.018 0.006" material="dark"/>
          <geom name="l_ear" class="visual" type="cylinder" fromto="0 0.08 0.11 0 0.1 0.11" size="0.035" material="silver"/>
          <geom name="r_ear" class="visual" type="cylinder" fromto="0 -0.08 0.11 0 -0.1 0.11" size="0.035" material="silver"/>
        </body>
      </body>

    <body name="LShoulderRollLink" pos="0 0.165 0.4">
      <inertial pos="0 0 0" mass="0.4" diaginertia="5e-4 5e-4 5e-4"/>
      <joint name="LShoulderRoll" axis="0 1 0" range="-3.141593 3.141593"/>
      <site name="l_shoulder" size="0.015"/>
      <geom name="l_shoulder_joint" class="visual" type="cylinder" fromto="0 -0.035 0 0 0.01 0" size="0.05" material="silver"/>
      <body name="LShoulderPitchLink">
        <inertial pos="-0.00414788 0.11061 -0.0815749" mass="2" fullinertia="0.00871058 0.00438637 0.00636139 0.000162386 -0.00011976 0.0031936"/>
        <joint name="LShoulderPitch" axis="1 0 0" range="-1.047198 2.443461"/>
        <geom name="l_shoulder_pad" class="visual" type="sphere" pos="-0.000452496 0.0120665 -0.00889908" size="0.062" material="gold"/>
        <geom name="l_upper_arm" class="visual" type="capsule" fromto="-0.00180998 0.0482662 -0.0355963 -0.00723993 0.193065 -0.142385" size="0.042" material="gold"/>
        <body name="LElbowYawLink" pos="-0.00829575 0.22122 -0.16315">
          <inertial pos="0 0 0" mass="0.3" diaginertia="3e-4 3e-4 3e-4"/>
          <joint name="LElbowYaw" axis="-0.0301664 0.804437 -0.593272" range="-3.141593 2.094395"/>
          <geom name="l_elbow" class="visual" type="sphere" size="0.043" material="silver"/>
          <body name="LElbowRollLink">
            <inertial pos="-0.00382309 0.0968516 -0.0828336" mass="1.2" fullinertia="0.00427951 0.00236534 0.00288015 7.56773e-05 -6.4724e-05 0.00163968"/>
            <joint name="LElbowRoll" axis="0 0.649968 0.759962" range="-2.268928 0.0872665"/>
            <site name="l_elbow" size="0.015"/>
            <geom name="l_forearm" class="arm" type="capsule" fromto="-0.00164918 0.0417791 -0.0357321 -0.00644678 0.163318 -0.13968" size="0.038" material="gold"/>
            <body name="LWristYawLink" pos="-0.00734633 0.186107 -0.15917">
              <inertial pos="0 0 0" mass="0.15" diaginertia="1e-4 1e-4 1e-4"/>
              <joint name="LWristYaw" axis="-0.029985 0.75962 -0.649675" range="-3.141593 2.094395"/>
              <geom name="l_wrist" class="visual" type="cylinder" fromto="0.0005997 -0.0151924 0.0129935 -0.000449775 0.0113943 -0.00974513" size="0.03" material="silver"/>
              <body name="LWristPitchLink">
                <inertial pos="-0.0023988 0.0607696 -0.051974" mass="0.4" fullinertia="0.000569649 0.000344961 0.00040539 8.88312e-06 -7.5974e-06 0.000192468"/>
                <joint name="LWristPitch" axis="0 0.649968 0.759962" range="-1.570796 1.570796"/>
                <site name="l_wrist" size="0.015"/>
                <geom name="l_palm" class="arm" type="ellipsoid" pos="-0.00194903 0.0493753 -0.0422289" zaxis="-0.029985 0.75962 -0.649675" size="0.022 0.038 0.05" material="gold"/>
                <geom name="l_fingers" class="visual" type="capsule" fromto="-0.0029985 0.075962 -0.0649675 -0.0041979 0.106347 -0.0909545" size="0.02" material="gold"/>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>

    <body name="RShoulderRollLink" pos="0 -0.165 0.4">
      <inertial pos="0 0 0" mass="0.4" diaginertia="5e-4 5e-4 5e-4"/>
      <joint name="RShoulderRoll" axis="0 1 0" range="-3.141593 3.141593"/>
      <site name="r_shoulder" size="0.015"/>
      <geom name="r_shoulder_joint" class="visual" type="cylinder" fromto="0 0.035 0 0 -0.01 0" size="0.05" material="silver"/>
      <body name="RShoulderPitchLink">
        <inertial pos="-0.00414788 -0.11061 -0.0815749" mass="2" fullinertia="0.00871058 0.00438637 0.00636139 -0.000162386 -0.00011976 -0.0031936"/>
        <joint name="RShoulderPitch" axis="1 0 0" range="-2.268928 1.22173"/>
        <geom name="r_shoulder_pad" class="visual" type="sphere" pos="-0.000452496 -0.0120665 -0.00889908" size="0.062" material="gold"/>
        <geom name="r_upper_arm" class="visual" type="capsule" fromto="-0.00180998 -0.0482662 -0.0355963 -0.00723993 -0.193065 -0.142385" size="0.042" material="gold"/>
        <body name="RElbowYawLink" pos="-0.00829575 -0.22122 -0.16315">
          <inertial pos="0 0 0" mass="0.3" diaginertia="3e-4 3e-4 3e-4"/>
          <joint name="RElbowYaw" axis="0.0301664 0.804437 0.593272" range="-3.141593 2.094395"/>
          <geom name="r_elbow" class="visual" type="sphere" size="0.043" material="silver"/>
          <body name="RElbowRollLink">
            <inertial pos="-0.00382309 -0.0968516 -0.0828336" mass="1.2" fullinertia="0.00427951 0.00236534 0.00288015 -7.56773e-05 -6.4724e-05 -0.00163968"/>
            <joint name="RElbowRoll" axis="0 -0.649968 0.759962" range="-0.0872665 2.268928"/>
            <site name="r_elbow" size="0.015"/>
            <geom name="r_forearm" class="arm" type="capsule" fromto="-0.00164918 -0.0417791 -0.0357321 -0.00644678 -0.163318 -0.13968" size="0.038" material="gold"/>
            <body name="RWristYawLink" pos="-0.00734633 -0.186107 -0.15917">
              <inertial pos="0 0 0" mass="0.15" diaginertia="1e-4 1e-4 1e-4"/>
              <joint name="RWristYaw" axis="0.029985 0.75962 0.649675" range="-3.141593 2.094395"/>
              <geom name="r_wrist" class="visual" type="cylinder" fromto="0.0005997 0.0151924 0.0129935 -0.000449775 -0.0113943 -0.00974513" size="0.03" material="silver"/>
              <body name="RWristPitchLink">
                <inertial pos="-0.0023988 -0.0607696 -0.051974" mass="0.4" fullinertia="0.000569649 0.000344961 0.00040539 -8.88312e-06 -7.5974e-06 -0.000192468"/>
                <joint name="RWristPitch" axis="0 0.649968 -0.759962" range="-1.570796 1.570796"/>
                <site name="r_wrist" size="0.015"/>
                <geom name="r_palm" class="arm" type="ellipsoid" pos="-0.00194903 -0.0493753 -0.0422289" zaxis="-0.029985 -0.75962 -0.649675" size="0.022 0.038 0.05" material="gold"/>
                <geom name="r_fingers" class="visual" type="capsule" fromto="-0.0029985 -0.075962 -0.0649675 -0.0041979 -0.106347 -0.0909545" size="0.02" material="gold"/>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
    </body>
  </worldbody>
</mujoco>
