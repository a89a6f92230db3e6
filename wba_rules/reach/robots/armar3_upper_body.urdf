<?xml version="1.0"?>
<!--
  An ARMAR-III-like humanoid upper body on a holonomic platform: wba-rules' own model, primitive
  geometry only (boxes, cylinders, spheres), for reachability maps and robot placement
  (wba_rules.reach). It is not KIT's model of ARMAR-III: it is built from the published structure
  of the robot and the segment lengths of the ARMAR-III model shipped with Simox; docs/guide/reach.md
  lists every number and its source.

  Sources
  - T. Asfour et al., "ARMAR-III: An Integrated Humanoid Platform for Sensory-Motor Control",
    IEEE-RAS Humanoids 2006: a holonomic wheeled platform, a 3-DoF hip, two 7-DoF arms
    (3 shoulder, 2 elbow, 2 wrist), a head on a neck.
  - Simox (KIT's robot simulation toolbox), VirtualRobot/data/robots/ArmarIII/ArmarIII.xml,
    ArmarIII-RightArm.xml and ArmarIII-RightHand.xml: hip 0.890 m above the platform's base,
    shoulder centre 0.485 m above the hip, shoulders 0.232 m either side of it, upper arm 0.310 m,
    forearm 0.240 m, tool centre point 0.130 m beyond the wrist, and the joint ranges below.

  Taken from Simox: the segment lengths above and the spans of the joint ranges (hip 3 x 90 deg;
  shoulder 186.9, 108.5 and 182.1 deg; elbow 114.6 deg of flexion; forearm 177.9, wrist 59.1 and
  81.8 deg). Estimates of ours: the platform (a cylinder of radius 0.35 m and height 0.70 m), every
  link's shape and thickness, the head (2 of ARMAR-III's 7 head joints, a sphere of radius 0.12 m),
  the zero pose (arms hanging), the axes and signs of the joints (so the larger part of each range
  lifts the arm forward or out), and small offsets Simox has and we leave out (the hip 0.158 m off
  the platform's centre, the shoulders 0.035 m behind the hip, 20 mm and 7.5 mm at the elbow); no
  elbow hyper-extension.

  Frames (REP 103): x forward, y left, z up; the root link "platform" stands on the floor (z = 0).
  The end effector "right_hand" is the right hand's tool centre point; its +z axis is the hand's
  approach direction (out along the fingers). Both arms have 10 joints from the platform (hip and
  arm); the right arm is written first, so it is the default end effector's chain (the tip of the
  longest chain, ties to the first in the file).
-->
<robot name="armar3_upper_body">

  <link name="platform">
    <visual><origin xyz="0 0 0.35"/><geometry><cylinder radius="0.35" length="0.70"/></geometry></visual>
    <collision><origin xyz="0 0 0.35"/><geometry><cylinder radius="0.35" length="0.70"/></geometry></collision>
  </link>

  <!-- Hip: pitch, roll, yaw, each +-45 deg (Simox), 0.890 m above the floor. -->
  <joint name="hip_pitch" type="revolute">
    <parent link="platform"/><child link="hip_pitch_link"/>
    <origin xyz="0 0 0.89"/><axis xyz="0 1 0"/>
    <limit lower="-0.7854" upper="0.7854" effort="100" velocity="1"/>
  </joint>
  <link name="hip_pitch_link">
    <visual><origin xyz="0 0 -0.095"/><geometry><cylinder radius="0.10" length="0.19"/></geometry></visual>
    <collision><origin xyz="0 0 -0.095"/><geometry><cylinder radius="0.10" length="0.19"/></geometry></collision>
  </link>
  <joint name="hip_roll" type="revolute">
    <parent link="hip_pitch_link"/><child link="hip_roll_link"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.7854" upper="0.7854" effort="100" velocity="1"/>
  </joint>
  <link name="hip_roll_link"/>
  <joint name="hip_yaw" type="revolute">
    <parent link="hip_roll_link"/><child link="torso"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.7854" upper="0.7854" effort="100" velocity="1"/>
  </joint>
  <link name="torso">
    <visual><origin xyz="0 0 0.26"/><geometry><box size="0.26 0.36 0.52"/></geometry></visual>
    <collision><origin xyz="0 0 0.26"/><geometry><box size="0.26 0.36 0.52"/></geometry></collision>
  </link>

  <!-- Right arm: shoulder (pitch, roll, upper-arm yaw), elbow, forearm yaw, wrist (roll, pitch).
       Negative shoulder pitch and elbow lift the hand forward; negative shoulder roll lifts it out. -->
  <joint name="right_shoulder_pitch" type="revolute">
    <parent link="torso"/><child link="right_shoulder_link"/>
    <origin xyz="0 -0.232 0.485"/><axis xyz="0 1 0"/>
    <limit lower="-1.8665" upper="1.3963" effort="50" velocity="1"/>
  </joint>
  <link name="right_shoulder_link">
    <visual><geometry><sphere radius="0.07"/></geometry></visual>
    <collision><geometry><sphere radius="0.07"/></geometry></collision>
  </link>
  <joint name="right_shoulder_roll" type="revolute">
    <parent link="right_shoulder_link"/><child link="right_shoulder_roll_link"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.6515" upper="0.2417" effort="50" velocity="1"/>
  </joint>
  <link name="right_shoulder_roll_link"/>
  <joint name="right_upper_arm_yaw" type="revolute">
    <parent link="right_shoulder_roll_link"/><child link="right_upper_arm"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.8869" upper="1.2905" effort="50" velocity="1"/>
  </joint>
  <link name="right_upper_arm">
    <visual><origin xyz="0 0 -0.155"/><geometry><cylinder radius="0.05" length="0.31"/></geometry></visual>
    <collision><origin xyz="0 0 -0.155"/><geometry><cylinder radius="0.05" length="0.31"/></geometry></collision>
  </link>
  <joint name="right_elbow" type="revolute">
    <parent link="right_upper_arm"/><child link="right_elbow_link"/>
    <origin xyz="0 0 -0.31"/><axis xyz="0 1 0"/>
    <limit lower="-1.9998" upper="0" effort="30" velocity="1"/>
  </joint>
  <link name="right_elbow_link"/>
  <joint name="right_forearm_yaw" type="revolute">
    <parent link="right_elbow_link"/><child link="right_forearm"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.2156" upper="1.8893" effort="30" velocity="1"/>
  </joint>
  <link name="right_forearm">
    <visual><origin xyz="0 0 -0.12"/><geometry><cylinder radius="0.04" length="0.24"/></geometry></visual>
    <collision><origin xyz="0 0 -0.12"/><geometry><cylinder radius="0.04" length="0.24"/></geometry></collision>
  </link>
  <joint name="right_wrist_roll" type="revolute">
    <parent link="right_forearm"/><child link="right_wrist_link"/>
    <origin xyz="0 0 -0.24"/><axis xyz="1 0 0"/>
    <limit lower="-0.5093" upper="0.5215" effort="10" velocity="1"/>
  </joint>
  <link name="right_wrist_link"/>
  <joint name="right_wrist_pitch" type="revolute">
    <parent link="right_wrist_link"/><child link="right_palm"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.5393" upper="0.8878" effort="10" velocity="1"/>
  </joint>
  <link name="right_palm">
    <visual><origin xyz="0 0 -0.08"/><geometry><box size="0.03 0.09 0.16"/></geometry></visual>
    <collision><origin xyz="0 0 -0.08"/><geometry><box size="0.03 0.09 0.16"/></geometry></collision>
  </link>
  <!-- The tool centre point, 0.130 m beyond the wrist; turned over so that its +z points out of the hand. -->
  <joint name="right_tcp" type="fixed">
    <parent link="right_palm"/><child link="right_hand"/>
    <origin xyz="0 0 -0.13" rpy="3.14159265359 0 0"/>
  </joint>
  <link name="right_hand"/>

  <!-- Left arm: the right arm mirrored in the x-z plane. -->
  <joint name="left_shoulder_pitch" type="revolute">
    <parent link="torso"/><child link="left_shoulder_link"/>
    <origin xyz="0 0.232 0.485"/><axis xyz="0 1 0"/>
    <limit lower="-1.8665" upper="1.3963" effort="50" velocity="1"/>
  </joint>
  <link name="left_shoulder_link">
    <visual><geometry><sphere radius="0.07"/></geometry></visual>
    <collision><geometry><sphere radius="0.07"/></geometry></collision>
  </link>
  <joint name="left_shoulder_roll" type="revolute">
    <parent link="left_shoulder_link"/><child link="left_shoulder_roll_link"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.2417" upper="1.6515" effort="50" velocity="1"/>
  </joint>
  <link name="left_shoulder_roll_link"/>
  <joint name="left_upper_arm_yaw" type="revolute">
    <parent link="left_shoulder_roll_link"/><child link="left_upper_arm"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.2905" upper="1.8869" effort="50" velocity="1"/>
  </joint>
  <link name="left_upper_arm">
    <visual><origin xyz="0 0 -0.155"/><geometry><cylinder radius="0.05" length="0.31"/></geometry></visual>
    <collision><origin xyz="0 0 -0.155"/><geometry><cylinder radius="0.05" length="0.31"/></geometry></collision>
  </link>
  <joint name="left_elbow" type="revolute">
    <parent link="left_upper_arm"/><child link="left_elbow_link"/>
    <origin xyz="0 0 -0.31"/><axis xyz="0 1 0"/>
    <limit lower="-1.9998" upper="0" effort="30" velocity="1"/>
  </joint>
  <link name="left_elbow_link"/>
  <joint name="left_forearm_yaw" type="revolute">
    <parent link="left_elbow_link"/><child link="left_forearm"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.8893" upper="1.2156" effort="30" velocity="1"/>
  </joint>
  <link name="left_forearm">
    <visual><origin xyz="0 0 -0.12"/><geometry><cylinder radius="0.04" length="0.24"/></geometry></visual>
    <collision><origin xyz="0 0 -0.12"/><geometry><cylinder radius="0.04" length="0.24"/></geometry></collision>
  </link>
  <joint name="left_wrist_roll" type="revolute">
    <parent link="left_forearm"/><child link="left_wrist_link"/>
    <origin xyz="0 0 -0.24"/><axis xyz="1 0 0"/>
    <limit lower="-0.5215" upper="0.5093" effort="10" velocity="1"/>
  </joint>
  <link name="left_wrist_link"/>
  <joint name="left_wrist_pitch" type="revolute">
    <parent link="left_wrist_link"/><child link="left_palm"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.5393" upper="0.8878" effort="10" velocity="1"/>
  </joint>
  <link name="left_palm">
    <visual><origin xyz="0 0 -0.08"/><geometry><box size="0.03 0.09 0.16"/></geometry></visual>
    <collision><origin xyz="0 0 -0.08"/><geometry><box size="0.03 0.09 0.16"/></geometry></collision>
  </link>
  <joint name="left_tcp" type="fixed">
    <parent link="left_palm"/><child link="left_hand"/>
    <origin xyz="0 0 -0.13" rpy="3.14159265359 0 0"/>
  </joint>
  <link name="left_hand"/>

  <!-- Head: neck pitch and yaw (estimates), 0.118 m above the shoulder centre (Simox). -->
  <joint name="neck_pitch" type="revolute">
    <parent link="torso"/><child link="neck_link"/>
    <origin xyz="0 0 0.603"/><axis xyz="0 1 0"/>
    <limit lower="-0.5236" upper="0.5236" effort="10" velocity="1"/>
  </joint>
  <link name="neck_link"/>
  <joint name="neck_yaw" type="revolute">
    <parent link="neck_link"/><child link="head"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5708" upper="1.5708" effort="10" velocity="1"/>
  </joint>
  <link name="head">
    <visual><origin xyz="0 0 0.12"/><geometry><sphere radius="0.12"/></geometry></visual>
    <collision><origin xyz="0 0 0.12"/><geometry><sphere radius="0.12"/></geometry></collision>
  </link>
</robot>
