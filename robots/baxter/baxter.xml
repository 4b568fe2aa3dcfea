<!-- Rethink Robotics Baxter, both arms on a fixed pedestal. Kinematics from the public Baxter
     URDF (baxter_common, baxter_description): joint origins, axes, limits, link inertials. Real size.
     Geometry is this project's own primitive approximation. See README.md. -->
<mujoco model="baxter">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.0025" integrator="implicitfast"/>

  <default>
    <joint type="hinge" limited="true" damping="2.0" armature="0.1"/>
    <geom contype="0" conaffinity="0" group="1" density="0"/>
    <site group="4" rgba="1 0.9 0.2 1"/>
    <default class="visual">
      <geom contype="0" conaffinity="0" group="1"/>
    </default>
    <!-- Self-collision pairs that mean something: forearm, wrist and gripper against the torso,
         pedestal and head. -->
    <default class="body">
      <geom contype="1" conaffinity="0" group="1"/>
    </default>
    <default class="arm">
      <geom contype="2" conaffinity="1" group="1"/>
    </default>
  </default>

  <asset>
    <material name="red" rgba="0.72 0.06 0.06 1" specular="0.5" shininess="0.5"/>
    <material name="black" rgba="0.12 0.12 0.13 1" specular="0.3"/>
    <material name="grey" rgba="0.45 0.46 0.48 1" specular="0.4"/>
    <material name="dark" rgba="0.22 0.22 0.24 1"/>
    <material name="screen" rgba="0.95 0.85 0.55 1" emission="0.4"/>
  </asset>

  <worldbody>
    <!-- The torso frame is the URDF base/torso link, on top of the 0.93 m pedestal. -->
    <body name="torso" pos="0 0 0.93">
      <inertial pos="0 0 0" mass="35.3365" fullinertia="1.84916 1.66267 0.802239 -0.000354 -0.154188 0.003292"/>
      <geom name="torso_column" class="body" type="box" pos="-0.06 0 0.2" size="0.13 0.13 0.2" material="dark"/>
      <geom name="shoulder_block" class="body" type="box" pos="0.0 0 0.11" size="0.12 0.18 0.06" material="black"/>
      <geom name="neck" class="body" type="cylinder" fromto="-0.02 0 0.4 -0.02 0 0.66" size="0.05" material="dark"/>
      <geom name="sonar_ring" class="visual" type="cylinder" fromto="0.01 0 0.8 0.01 0 0.83" size="0.09" material="black"/>
      <geom name="back_pack" class="body" type="box" pos="-0.16 0 0.25" size="0.06 0.11 0.18" material="dark"/>
      <geom name="pedestal_column" class="body" type="cylinder" fromto="-0.03 0 -0.02 -0.03 0 -0.78" size="0.1" material="black"/>
      <geom name="pedestal_base" class="visual" type="box" pos="-0.03 0 -0.87" size="0.33 0.33 0.05" material="dark"/>
      <geom name="pedestal_cap" class="body" type="box" pos="-0.04 0 -0.02" size="0.14 0.14 0.025" material="black"/>
      <!-- Head: head_pan is not part of the command vector, so the head is fixed at zero. -->
      <body name="head" pos="0.06 0 0.686">
        <geom name="head_pan" class="visual" type="cylinder" fromto="-0.02 0 -0.03 -0.02 0 0.03" size="0.06" material="black"/>
        <geom name="screen" class="body" type="box" pos="0.11 0 0.0" quat="0.995953 0 0.0898785 0" size="0.015 0.14 0.1" material="black"/>
        <geom name="face" class="visual" type="box" pos="0.126 0 0.0" quat="0.995953 0 0.0898785 0" size="0.002 0.12 0.08" material="screen"/>
      </body>

    <body name="left_arm_mount" pos="0.024645 0.219645 0.118588" quat="0.923879 0 0 0.382684">
      <geom name="left_mount" class="visual" type="cylinder" fromto="0 0 -0.02 0 0 0.011" size="0.085" material="black"/>
      <body name="left_upper_shoulder" pos="0.055695 0 0.011038">
        <inertial pos="0.01783 0.00086 0.19127" mass="5.70044" fullinertia="0.047091 0.0376698 0.0359599 0.000127876 0.0061487 0.000780869"/>
        <joint name="left_s0" axis="0 0 1" range="-1.70168 1.70168"/>
        <geom name="left_s0_housing" class="visual" type="cylinder" fromto="0 0 0 0 0 0.2" size="0.075" material="red"/>
        <geom name="left_s0_cap" class="visual" type="capsule" fromto="0 0 0.2 0.069 0 0.27035" size="0.07" material="red"/>
        <body name="left_lower_shoulder" pos="0.069 0 0.27035" quat="0.707107 -0.707107 0 0">
          <inertial pos="0.06845 0.00269 -0.00529" mass="3.22698" fullinertia="0.0117521 0.027886 0.0207875 -0.000300964 0.00207676 -0.00018822"/>
          <joint name="left_s1" axis="0 0 1" range="-2.147 1.047"/>
          <site name="left_shoulder" size="0.02"/>
          <geom name="left_s1_housing" class="visual" type="cylinder" fromto="0 0 -0.075 0 0 0.075" size="0.07" material="black"/>
          <geom name="left_s1_link" class="visual" type="capsule" fromto="0.03 0 0 0.09 0 0" size="0.06" material="red"/>
          <body name="left_upper_elbow" pos="0.102 0 0" quat="0.5 0.5 0.5 0.5">
            <inertial pos="-0.00276 0.00132 0.18086" mass="4.31272" fullinertia="0.0266173 0.0284436 0.0124801 0.000292706 0.0039219 0.00108389"/>
            <joint name="left_e0" axis="0 0 1" range="-3.05418 3.05418"/>
            <geom name="left_upper_arm" class="visual" type="cylinder" fromto="0 0 0 0 0 0.19" size="0.06" material="red"/>
            <geom name="left_e0_cap" class="visual" type="capsule" fromto="0 0 0.19 0.069 0 0.26242" size="0.058" material="red"/>
            <body name="left_lower_elbow" pos="0.069 0 0.26242" quat="0.5 -0.5 -0.5 -0.5">
              <inertial pos="0.02611 0.00159 -0.01117" mass="2.07206" fullinertia="0.00711583 0.0131823 0.00926852 0.000360362 0.00074595 -0.000196634"/>
              <joint name="left_e1" axis="0 0 1" range="-0.05 2.618"/>
              <site name="left_elbow" size="0.02"/>
              <geom name="left_e1_housing" class="visual" type="cylinder" fromto="0 0 -0.065 0 0 0.065" size="0.062" material="black"/>
              <geom name="left_e1_link" class="arm" type="capsule" fromto="0.03 0 0 0.088 0 0" size="0.052" material="red"/>
              <body name="left_upper_forearm" pos="0.10359 0 0" quat="0.5 0.5 0.5 0.5">
                <inertial pos="-0.00168 0.0046 0.13952" mass="2.24665" fullinertia="0.0166774 0.0167546 0.00374631 0.000184037 0.000186576 -0.000647324"/>
                <joint name="left_w0" axis="0 0 1" range="-3.059 3.059"/>
                <geom name="left_forearm" class="arm" type="cylinder" fromto="0 0 0 0 0 0.2" size="0.048" material="red"/>
                <geom name="left_w0_cap" class="arm" type="capsule" fromto="0 0 0.2 0.01 0 0.2707" size="0.046" material="red"/>
                <body name="left_lower_forearm" pos="0.01 0 0.2707" quat="0.5 -0.5 -0.5 -0.5">
                  <inertial pos="0.06041 0.00697 0.006" mass="1.60979" fullinertia="0.00387607 0.00700538 0.00552755 -0.000443848 -0.00021115 0.000153481"/>
                  <joint name="left_w1" axis="0 0 1" range="-1.5708 2.094"/>
                  <site name="left_wrist" size="0.02"/>
                  <geom name="left_w1_housing" class="visual" type="cylinder" fromto="0 0 -0.055 0 0 0.055" size="0.05" material="black"/>
                  <geom name="left_w1_link" class="arm" type="capsule" fromto="0.035 0 0 0.085 0 0" size="0.045" material="red"/>
                  <body name="left_wrist" pos="0.115975 0 0" quat="0.5 0.5 0.5 0.5">
                    <inertial pos="0.00198 0.00125 0.01855" mass="0.35093" fullinertia="0.000252892 0.00026886 0.000307412 5.75311e-06 -1.59345e-06 -5.19818e-06"/>
                    <joint name="left_w2" axis="0 0 1" range="-3.059 3.059"/>
                    <geom name="left_w2_housing" class="arm" type="cylinder" fromto="0 0 0 0 0 0.1" size="0.042" material="black"/>
                    <body name="left_hand" pos="0 0 0.11355">
                      <inertial pos="0.01093 0.00042 -0.01532" mass="0.19125" fullinertia="0.00017588 0.000211664 0.000237454 1.47073e-06 2.43633e-05 1.72689e-06"/>
                      <geom name="left_gripper_base" class="arm" type="box" pos="0 0 0.012" size="0.025 0.065 0.016" material="grey"/>
                      <geom name="left_finger_a" class="visual" type="box" pos="0 0.05 0.07" size="0.01 0.006 0.045" material="grey"/>
                      <geom name="left_finger_b" class="visual" type="box" pos="0 -0.05 0.07" size="0.01 0.006 0.045" material="grey"/>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>

    <body name="right_arm_mount" pos="0.024645 -0.219645 0.118588" quat="0.923879 0 0 -0.382684">
      <geom name="right_mount" class="visual" type="cylinder" fromto="0 0 -0.02 0 0 0.011" size="0.085" material="black"/>
      <body name="right_upper_shoulder" pos="0.055695 0 0.011038">
        <inertial pos="0.01783 0.00086 0.19127" mass="5.70044" fullinertia="0.047091 0.0376698 0.0359599 0.000127876 0.0061487 0.000780869"/>
        <joint name="right_s0" axis="0 0 1" range="-1.70168 1.70168"/>
        <geom name="right_s0_housing" class="visual" type="cylinder" fromto="0 0 0 0 0 0.2" size="0.075" material="red"/>
        <geom name="right_s0_cap" class="visual" type="capsule" fromto="0 0 0.2 0.069 0 0.27035" size="0.07" material="red"/>
        <body name="right_lower_shoulder" pos="0.069 0 0.27035" quat="0.707107 -0.707107 0 0">
          <inertial pos="0.06845 0.00269 -0.00529" mass="3.22698" fullinertia="0.0117521 0.027886 0.0207875 -0.000300964 0.00207676 -0.00018822"/>
          <joint name="right_s1" axis="0 0 1" range="-2.147 1.047"/>
          <site name="right_shoulder" size="0.02"/>
          <geom name="right_s1_housing" class="visual" type="cylinder" fromto="0 0 -0.075 0 0 0.075" size="0.07" material="black"/>
          <geom name="right_s1_link" class="visual" type="capsule" fromto="0.03 0 0 0.09 0 0" size="0.06" material="red"/>
          <body name="right_upper_elbow" pos="0.102 0 0" quat="0.5 0.5 0.5 0.5">
            <inertial pos="-0.00276 0.00132 0.18086" mass="4.31272" fullinertia="0.0266173 0.0284436 0.0124801 0.000292706 0.0039219 0.00108389"/>
            <joint name="right_e0" axis="0 0 1" range="-3.05418 3.05418"/>
            <geom name="right_upper_arm" class="visual" type="cylinder" fromto="0 0 0 0 0 0.19" size="0.06" material="red"/>
            <geom name="right_e0_cap" class="visual" type="capsule" fromto="0 0 0.19 0.069 0 0.26242" size="0.058" material="red"/>
            <body name="right_lower_elbow" pos="0.069 0 0.26242" quat="0.5 -0.5 -0.5 -0.5">
              <inertial pos="0.02611 0.00159 -0.01117" mass="2.07206" fullinertia="0.00711583 0.0131823 0.00926852 0.000360362 0.00074595 -0.000196634"/>
              <joint name="right_e1" axis="0 0 1" range="-0.05 2.618"/>
              <site name="right_elbow" size="0.02"/>
              <geom name="right_e1_housing" class="visual" type="cylinder" fromto="0 0 -0.065 0 0 0.065" size="0.062" material="black"/>
              <geom name="right_e1_link" class="arm" type="capsule" fromto="0.03 0 0 0.088 0 0" size="0.052" material="red"/>
              <body name="right_upper_forearm" pos="0.10359 0 0" quat="0.5 0.5 0.5 0.5">
                <inertial pos="-0.00168 0.0046 0.13952" mass="2.24665" fullinertia="0.0166774 0.0167546 0.00374631 0.000184037 0.000186576 -0.000647324"/>
                <joint name="right_w0" axis="0 0 1" range="-3.059 3.059"/>
                <geom name="right_forearm" class="arm" type="cylinder" fromto="0 0 0 0 0 0.2" size="0.048" material="red"/>
                <geom name="right_w0_cap" class="arm" type="capsule" fromto="0 0 0.2 0.01 0 0.2707" size="0.046" material="red"/>
                <body name="right_lower_forearm" pos="0.01 0 0.2707" quat="0.5 -0.5 -0.5 -0.5">
                  <inertial pos="0.06041 0.00697 0.006" mass="1.60979" fullinertia="0.00387607 0.00700538 0.00552755 -0.000443848 -0.00021115 0.000153481"/>
                  <joint name="right_w1" axis="0 0 1" range="-1.5708 2.094"/>
                  <site name="right_wrist" size="0.02"/>
                  <geom name="right_w1_housing" class="visual" type="cylinder" fromto="0 0 -0.055 0 0 0.055" size="0.05" material="black"/>
                  <geom name="right_w1_link" class="arm" type="capsule" fromto="0.035 0 0 0.085 0 0" size="0.045" material="red"/>
                  <body name="right_wrist" pos="0.115975 0 0" quat="0.5 0.5 0.5 0.5">
                    <inertial pos="0.00198 0.00125 0.01855" mass="0.35093" fullinertia="0.000252892 0.00026886 0.000307412 5.75311e-06 -1.59345e-06 -5.19818e-06"/>
                    <joint name="right_w2" axis="0 0 1" range="-3.059 3.059"/>
                    <geom name="right_w2_housing" class="arm" type="cylinder" fromto="0 0 0 0 0 0.1" size="0.042" material="black"/>
                    <body name="right_hand" pos="0 0 0.11355">
                      <inertial pos="0.01093 0.00042 -0.01532" mass="0.19125" fullinertia="0.00017588 0.000211664 0.000237454 1.47073e-06 2.43633e-05 1.72689e-06"/>
                      <geom name="right_gripper_base" class="arm" type="box" pos="0 0 0.012" size="0.025 0.065 0.016" material="grey"/>
                      <geom name="right_finger_a" class="visual" type="box" pos="0 0.05 0.07" size="0.01 0.006 0.045" material="grey"/>
                      <geom name="right_finger_b" class="visual" type="box" pos="0 -0.05 0.07" size="0.01 0.006 0.045" material="grey"/>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
    </body>
  </worldbody>
</mujoco>
