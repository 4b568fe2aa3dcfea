<!-- Aldebaran (SoftBank) NAO H25 V5, upper body. Kinematics from the public NAO URDF
     (nao_robot, NaoH25V50): joint origins, axes and limits; link inertials copied from it.
     Geometry is this project's own primitive approximation. See README.md. -->
<mujoco model="nao">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.0025" integrator="implicitfast"/>

  <default>
    <joint type="hinge" limited="true" damping="0.05" armature="0.005"/>
    <geom contype="0" conaffinity="0" group="1" density="0"/>
    <site group="4" rgba="1 0.2 0.2 1"/>
    <default class="visual">
      <geom contype="0" conaffinity="0" group="1"/>
    </default>
    <!-- Self-collision pairs that mean something: forearm and hand against torso and head. -->
    <default class="body">
      <geom contype="1" conaffinity="0" group="1"/>
    </default>
    <default class="arm">
      <geom contype="2" conaffinity="1" group="1"/>
    </default>
  </default>

  <asset>
    <material name="white" rgba="0.93 0.93 0.91 1" specular="0.4" shininess="0.5"/>
    <material name="grey" rgba="0.42 0.44 0.48 1" specular="0.3"/>
    <material name="accent" rgba="0.95 0.45 0.08 1" specular="0.3"/>
    <material name="dark" rgba="0.08 0.08 0.1 1"/>
    <material name="eye" rgba="0.2 0.6 1.0 1" emission="0.6"/>
  </asset>

  <worldbody>
    <body name="torso" pos="0 0 0.333">
      <inertial pos="-0.00413 0 0.04342" mass="1.04956" fullinertia="0.00308361 0.0028835 0.0015924 1.43116e-05 -3.30211e-05 -2.70793e-05"/>
      <geom name="chest" class="body" type="box" pos="-0.008 0 0.062" size="0.045 0.06 0.052" material="white"/>
      <geom name="chest_plate" class="visual" type="cylinder" fromto="0.036 0 0.07 0.042 0 0.07" size="0.026" material="grey"/>
      <geom name="chest_button" class="visual" type="sphere" pos="0.045 0 0.058" size="0.008" material="accent"/>
      <geom name="neck_base" class="visual" type="cylinder" fromto="0 0 0.11 0 0 0.125" size="0.022" material="grey"/>
      <geom name="belly" class="body" type="box" pos="-0.01 0 -0.005" size="0.04 0.05 0.022" material="grey"/>
      <geom name="pelvis" class="body" type="box" pos="-0.012 0 -0.05" size="0.042 0.06 0.028" material="white"/>
      <!-- Legs: fixed at NAO's zero leg pose, for looks only (no joints, no contacts). -->
      <geom name="l_thigh" class="visual" type="capsule" fromto="0 0.05 -0.095 0 0.05 -0.175" size="0.034" material="white"/>
      <geom name="l_knee" class="visual" type="sphere" pos="0.004 0.05 -0.185" size="0.03" material="grey"/>
      <geom name="l_shin" class="visual" type="capsule" fromto="0 0.05 -0.2 0 0.05 -0.27" size="0.031" material="white"/>
      <geom name="l_foot" class="visual" type="box" pos="0.02 0.055 -0.315" size="0.075 0.042 0.017" material="white"/>
      <geom name="r_thigh" class="visual" type="capsule" fromto="0 -0.05 -0.095 0 -0.05 -0.175" size="0.034" material="white"/>
      <geom name="r_knee" class="visual" type="sphere" pos="0.004 -0.05 -0.185" size="0.03" material="grey"/>
      <geom name="r_shin" class="visual" type="capsule" fromto="0 -0.05 -0.2 0 -0.05 -0.27" size="0.031" material="white"/>
      <geom name="r_foot" class="visual" type="box" pos="0.02 -0.055 -0.315" size="0.075 0.042 0.017" material="white"/>

      <body name="Neck" pos="0 0 0.1265">
        <inertial pos="-1e-05 0 -0.02742" mass="0.07842" fullinertia="1.60324e-05 1.70394e-05 5.53372e-06 1.57e-09 3.16276e-09 -5.295e-08"/>
        <joint name="HeadYaw" axis="0 0 1" range="-2.08567 2.08567"/>
        <body name="Head">
          <inertial pos="-0.00112 0 0.05258" mass="0.60533" fullinertia="0.000957766 0.000816836 0.000984976 8.78814e-06 5.33702e-06 -2.99579e-05"/>
          <joint name="HeadPitch" axis="0 1 0" range="-0.671952 0.514872"/>
          <geom name="head" class="body" type="sphere" pos="-0.005 0 0.062" size="0.058" material="white"/>
          <geom name="face" class="visual" type="ellipsoid" pos="0.022 0 0.058" size="0.04 0.05 0.04" material="grey"/>
          <geom name="l_eye" class="visual" type="sphere" pos="0.05 0.024 0.068" size="0.011" material="eye"/>
          <geom name="r_eye" class="visual" type="sphere" pos="0.05 -0.024 0.068" size="0.011" material="eye"/>
          <geom name="l_ear" class="visual" type="cylinder" fromto="-0.005 0.052 0.06 -0.005 0.064 0.06" size="0.026" material="grey"/>
          <geom name="r_ear" class="visual" type="cylinder" fromto="-0.005 -0.052 0.06 -0.005 -0.064 0.06" size="0.026" material="grey"/>
        </body>
      </body>

    <body name="LShoulder" pos="0 0.098 0.1">
      <inertial pos="-0.00165 -0.02663 0.00014" mass="0.09304" fullinertia="1.83025e-05 1.39005e-05 2.01862e-05 2.06011e-06 1.88776e-09 -3.66592e-07"/>
      <joint name="LShoulderPitch" axis="0 1 0" range="-2.08567 2.08567"/>
      <site name="l_shoulder" size="0.008"/>
      <geom name="l_shoulder_cap" class="visual" type="sphere" size="0.03" material="grey"/>
      <body name="LBicep">
        <inertial pos="0.02455 0.00563 0.0033" mass="0.15777" fullinertia="8.7181e-05 0.000274712 0.000241812 -2.53381e-05 -1.4213e-05 4.71439e-07"/>
        <joint name="LShoulderRoll" axis="0 0 1" range="-0.314159 1.32645"/>
        <geom name="l_upper_arm" class="visual" type="capsule" fromto="0.02 0.004 0 0.085 0.014 0" size="0.026" material="white"/>
        <geom name="l_bicep_stripe" class="visual" type="cylinder" fromto="0.045 0.009 0 0.06 0.011 0" size="0.0275" material="accent"/>
        <body name="LElbow" pos="0.105 0.015 0">
          <inertial pos="-0.02744 0 -0.00014" mass="0.06483" fullinertia="5.59588e-06 2.66179e-05 2.76294e-05 4.21e-09 2.92241e-07 -1.84e-09"/>
          <joint name="LElbowYaw" axis="1 0 0" range="-2.08567 2.08567"/>
          <geom name="l_elbow_cap" class="visual" type="sphere" size="0.022" material="grey"/>
          <body name="LForeArm">
            <inertial pos="0.02556 0.00281 0.00076" mass="0.07761" fullinertia="2.46746e-05 3.83837e-05 3.59708e-05 3.23152e-06 1.58221e-06 1.39194e-07"/>
            <joint name="LElbowRoll" axis="0 0 1" range="-1.54462 -0.0349066"/>
            <site name="l_elbow" size="0.008"/>
            <geom name="l_forearm" class="arm" type="capsule" fromto="0.02 0 0 0.05 0 0" size="0.023" material="white"/>
            <body name="l_wrist" pos="0.05595 0 0">
              <inertial pos="0.03434 -0.00088 0.00308" mass="0.18533" fullinertia="6.86477e-05 0.000135756 0.000133228 1.15465e-07 -2.87254e-06 2.67539e-06"/>
              <joint name="LWristYaw" axis="1 0 0" range="-1.82387 1.82387"/>
              <site name="l_wrist" size="0.008"/>
              <geom name="l_wrist_ring" class="visual" type="cylinder" fromto="0 0 0 0.012 0 0" size="0.021" material="grey"/>
              <geom name="l_palm" class="arm" type="box" pos="0.038 0 -0.004" size="0.026 0.012 0.022" material="white"/>
              <body name="l_fingers" pos="0.064 0 -0.006" quat="0.939373 0 0 -0.342898">
                <inertial pos="0.015 0 0" mass="0.02" diaginertia="2e-6 2e-6 2e-6"/>
                <joint name="LHand" axis="0 0 1" range="0 1" damping="0.01" armature="0.001"/>
                <geom name="l_fingers" class="visual" type="box" pos="0.016 0 0" size="0.016 0.01 0.018" material="grey"/>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>

    <body name="RShoulder" pos="0 -0.098 0.1">
      <inertial pos="-0.00165 0.02663 0.00014" mass="0.09304" fullinertia="1.83025e-05 1.39005e-05 2.01862e-05 -2.06011e-06 1.88776e-09 3.66592e-07"/>
      <joint name="RShoulderPitch" axis="0 1 0" range="-2.08567 2.08567"/>
      <site name="r_shoulder" size="0.008"/>
      <geom name="r_shoulder_cap" class="visual" type="sphere" size="0.03" material="grey"/>
      <body name="RBicep">
        <inertial pos="0.02455 -0.00563 0.0033" mass="0.15777" fullinertia="0.000103401 0.00027077 0.000254529 5.48849e-05 -1.32643e-05 9.16707e-06"/>
        <joint name="RShoulderRoll" axis="0 0 1" range="-1.32645 0.314159"/>
        <geom name="r_upper_arm" class="visual" type="capsule" fromto="0.02 -0.004 0 0.085 -0.014 0" size="0.026" material="white"/>
        <geom name="r_bicep_stripe" class="visual" type="cylinder" fromto="0.045 -0.009 0 0.06 -0.011 0" size="0.0275" material="accent"/>
        <body name="RElbow" pos="0.105 -0.015 0">
          <inertial pos="-0.02744 0 -0.00014" mass="0.06483" fullinertia="5.59588e-06 2.66179e-05 2.76294e-05 4.21e-09 2.92241e-07 -1.84e-09"/>
          <joint name="RElbowYaw" axis="1 0 0" range="-2.08567 2.08567"/>
          <geom name="r_elbow_cap" class="visual" type="sphere" size="0.022" material="grey"/>
          <body name="RForeArm">
            <inertial pos="0.02556 -0.00281 0.00076" mass="0.07761" fullinertia="2.47331e-05 3.84719e-05 3.59319e-05 -3.2418e-06 9.06451e-07 -1.38804e-07"/>
            <joint name="RElbowRoll" axis="0 0 1" range="0.0349066 1.54462"/>
            <site name="r_elbow" size="0.008"/>
            <geom name="r_forearm" class="arm" type="capsule" fromto="0.02 0 0 0.05 0 0" size="0.023" material="white"/>
            <body name="r_wrist" pos="0.05595 0 0">
              <inertial pos="0.03434 0.00088 0.00308" mass="0.18533" fullinertia="6.86477e-05 0.000135756 0.000133228 1.13165e-05 -2.87254e-06 3.68003e-06"/>
              <joint name="RWristYaw" axis="1 0 0" range="-1.82387 1.82387"/>
              <site name="r_wrist" size="0.008"/>
              <geom name="r_wrist_ring" class="visual" type="cylinder" fromto="0 0 0 0.012 0 0" size="0.021" material="grey"/>
              <geom name="r_palm" class="arm" type="box" pos="0.038 0 -0.004" size="0.026 0.012 0.022" material="white"/>
              <body name="r_fingers" pos="0.064 0 -0.006" quat="0.939373 0 0 0.342898">
                <inertial pos="0.015 0 0" mass="0.02" diaginertia="2e-6 2e-6 2e-6"/>
                <joint name="RHand" axis="0 0 -1" range="0 1" damping="0.01" armature="0.001"/>
                <geom name="r_fingers" class="visual" type="box" pos="0.016 0 0" size="0.016 0.01 0.018" material="grey"/>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
    </body>
  </worldbody>
</mujoco>
