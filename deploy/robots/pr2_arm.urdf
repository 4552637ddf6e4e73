<?xml version="1.0"?>
<!-- SPDX-License-Identifier: Apache-2.0 -->
<!--
  The PR2's right arm, kinematics only (no meshes, no inertia): 7 moving
  joints from the torso to the gripper, and `tool_frame` at the grasp point
  between the fingertips. Link lengths, joint axes and joint limits are the
  published ones of the PR2's description (pr2_description: shoulder_v0,
  upper_arm_v0, forearm_v0, gripper_v0 and robots/pr2.urdf.xacro, right side,
  reflect = -1); docs/reachability.md lists each number and its source.

  Root: torso_lift_link, the PR2's torso frame (x forward, y left, z up). The
  file does not say where the torso stands: the loader takes its pose in the
  world, X_W_torso, as a parameter (gkplan::reach::CalcTorsoPose builds it from
  the base footprint pose and the torso lift).
  Lengths in metres, angles in radians; effort [N m] and velocity [rad/s]
  limits are the published ones (velocity scaled by the description's 0.6).
-->
<robot name="pr2_right_arm">
  <link name="torso_lift_link"/>

  <!-- Shoulder (shoulder_v0): pan about z, the right shoulder 0.188 m to the
       torso's right; lift about y 0.1 m in front of the pan axis; upper-arm
       roll about x. Right-side limits: pan = -pi/4 -/+ 1.5, roll = -1.55 -/+ 2.35. -->
  <link name="r_shoulder_pan_link"/>
  <joint name="r_shoulder_pan_joint" type="revolute">
    <parent link="torso_lift_link"/>
    <child link="r_shoulder_pan_link"/>
    <origin xyz="0 -0.188 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.2853981634" upper="0.7146018366" effort="30" velocity="2.088"/>
  </joint>

  <link name="r_shoulder_lift_link"/>
  <joint name="r_shoulder_lift_joint" type="revolute">
    <parent link="r_shoulder_pan_link"/>
    <child link="r_shoulder_lift_link"/>
    <origin xyz="0.1 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.5236" upper="1.3963" effort="30" velocity="2.082"/>
  </joint>

  <link name="r_upper_arm_roll_link"/>
  <joint name="r_upper_arm_roll_joint" type="revolute">
    <parent link="r_shoulder_lift_link"/>
    <child link="r_upper_arm_roll_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-3.9" upper="0.8" effort="30" velocity="3.27"/>
  </joint>

  <!-- Upper arm (upper_arm_v0): 0.4 m from the shoulder to the elbow flex
       axis; elbow flex about y; forearm roll about x, continuous. -->
  <link name="r_upper_arm_link"/>
  <joint name="r_upper_arm_joint" type="fixed">
    <parent link="r_upper_arm_roll_link"/>
    <child link="r_upper_arm_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>

  <link name="r_elbow_flex_link"/>
  <joint name="r_elbow_flex_joint" type="revolute">
    <parent link="r_upper_arm_link"/>
    <child link="r_elbow_flex_link"/>
    <origin xyz="0.4 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.3213" upper="0.0" effort="30" velocity="3.3"/>
  </joint>

  <link name="r_forearm_roll_link"/>
  <joint name="r_forearm_roll_joint" type="continuous">
    <parent link="r_elbow_flex_link"/>
    <child link="r_forearm_roll_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit effort="30" velocity="3.6"/>
  </joint>

  <!-- Forearm (forearm_v0): 0.321 m from the elbow to the wrist flex axis;
       wrist flex about y; wrist roll about x, continuous. -->
  <link name="r_forearm_link"/>
  <joint name="r_forearm_joint" type="fixed">
    <parent link="r_forearm_roll_link"/>
    <child link="r_forearm_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>

  <link name="r_wrist_flex_link"/>
  <joint name="r_wrist_flex_joint" type="revolute">
    <parent link="r_forearm_link"/>
    <child link="r_wrist_flex_link"/>
    <origin xyz="0.321 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.18" upper="0.0" effort="10" velocity="3.078"/>
  </joint>

  <link name="r_wrist_roll_link"/>
  <joint name="r_wrist_roll_joint" type="continuous">
    <parent link="r_wrist_flex_link"/>
    <child link="r_wrist_roll_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit effort="10" velocity="3.6"/>
  </joint>

  <!-- Gripper (gripper_v0): the palm at the wrist roll frame, the tool frame
       0.18 m ahead of it between the fingertips; +x is the approach
       direction, the fingers close along y. -->
  <link name="r_gripper_palm_link"/>
  <joint name="r_gripper_palm_joint" type="fixed">
    <parent link="r_wrist_roll_link"/>
    <child link="r_gripper_palm_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>

  <link name="tool_frame"/>
  <joint name="r_gripper_tool_joint" type="fixed">
    <parent link="r_gripper_palm_link"/>
    <child link="tool_frame"/>
    <origin xyz="0.18 0 0" rpy="0 0 0"/>
  </joint>
</robot>
