<?xml version="1.0"?>
<!--
  Unitree R1 humanoid for the soccer engine: 12 actuated leg joints, upper body fixed.
  Written from the figures in shared/r1.md, which were read from the public Unitree models:
    [MJCF]  unitreerobotics/unitree_mujoco  unitree_robots/r1/R1_C++.xml (commit c598f103)
    [URDF]  unitreerobotics/unitree_ros     robots/r1_description/R1.urdf (commit 8ab33595)
    [MJLAB] unitreerobotics/unitree_rl_mjlab src/assets/robots/unitree_r1/r1_constants.py (HOME pose)
  No file of those repositories is copied; only their numbers.
  Frames: z up, x forward, y left (URDF/ROS). SI units, radians.
  Leg joints (origins, rpy, axes, limits, effort, velocity): r1.md table 1, unchanged, including the
    25 deg (0.436332 rad) roll of the hip-pitch frames that the hip-roll frames undo.
  Inertials: pelvis = URDF pelvis_link + imu_in_pelvis_link merged (2.25001 kg; the imu frame
    offset (0.0762, 0, -0.0884) is the MJCF imu geom pos); hip_pitch, hip_roll, hip_yaw,
    ankle_pitch = URDF full tensors (r1.md 2b); knee (2.37477 kg incl. ankle A/B links and rods)
    and ankle_roll (0.481688 kg incl. constraint links) = MJCF lumped bodies, diaginertia rotated
    by the MJCF inertial quat into the link frame; upper body = MJCF bodies (r1.md 2a), same
    rotation (the arm inertial quats, which r1.md leaves out, read from the [MJCF]).
    Right side mirrors the left (y, ixy, iyz change sign). Total mass 28.932 kg.
  Non-leg joints (waist roll/yaw, shoulder pitch/roll/yaw, elbow, wrist roll) are FIXED in the
    standing (HOME) pose: waist 0, shoulder_pitch 0.35, shoulder_roll +0.18 (L) / -0.18 (R),
    shoulder_yaw 0, elbow 0.87, wrist_roll 0; the joint angle is baked into the fixed origin rpy.
    The head is part of torso_link (welded, as in the MJCF).
  ESTIMATES: r1.md does not list the upper-body joint origins. The origins used here were read
    from the [MJCF] body pos/quat values (waist_roll at the pelvis origin, torso at
    (0.0325, 0, 0.049), shoulder pitch at (0, +-0.085688, 0.19749) in the torso with a
    +-15 deg roll, ...), with the HOME angles applied; treat them as derived estimates.
    Check: with the arm angles at 0 they give the whole-body COM of r1.md section 3
    (0.661 m above the sole, x +0.036 m); with the HOME arms baked in, 0.656 m, x +0.019 m.
  Collision shapes are primitives only (box, cylinder, sphere), hand-placed estimates except the
    foot box and the 4 foot spheres, which are the MJCF foot geoms. Sole (sphere bottoms) is
    0.7426 m below the pelvis origin at zero pose; head sphere top 0.4894 m above it
    (overall height 1.232 m). No visual elements.
  Joint dynamics: MJCF joint defaults damping 0.001, frictionloss 0.1 (armature 0.01 is not
    expressible in URDF).
-->
<robot name="r1">
  <link name="pelvis_link">
    <!-- URDF pelvis_link + imu_in_pelvis_link merged (= MJCF pelvis 2.25001 kg) -->
    <inertial>
      <origin xyz="0.0269880514 0.000184581274 -0.0704105867" rpy="0 0 0"/>
      <mass value="2.25001"/>
      <inertia ixx="0.00646181" ixy="4.93823382e-06" ixz="3.75936457e-05" iyy="0.00381756434" iyz="-1.19948536e-05" izz="0.00620550541"/>
    </inertial>
    <collision>
      <origin xyz="0.02 0 -0.0475" rpy="0 0 0"/>
      <geometry><box size="0.12 0.14 0.085"/></geometry>
    </collision>
  </link>
  <link name="left_hip_pitch_link">
    <!-- URDF -->
    <inertial>
      <origin xyz="-0.003907 0.0415 -0.043716" rpy="0 0 0"/>
      <mass value="0.935482"/>
      <inertia ixx="0.001046" ixy="2.2e-05" ixz="-3.1e-05" iyy="0.000943" iyz="0.000145" izz="0.000624"/>
    </inertial>
  </link>
  <link name="left_hip_roll_link">
    <!-- URDF -->
    <inertial>
      <origin xyz="-0.008002 -0.00206 -0.032798" rpy="0 0 0"/>
      <mass value="0.207609"/>
      <inertia ixx="0.000246" ixy="-1.3e-05" ixz="-5.6e-05" iyy="0.000231" iyz="-1e-05" izz="0.000239"/>
    </inertial>
  </link>
  <link name="left_hip_yaw_link">
    <!-- URDF -->
    <inertial>
      <origin xyz="-0.010059 -0.004848 -0.093609" rpy="0 0 0"/>
      <mass value="1.73967"/>
      <inertia ixx="0.008099" ixy="-0.000112" ixz="-0.001134" iyy="0.008338" iyz="-0.00058" izz="0.001513"/>
    </inertial>
    <collision>
      <origin xyz="-0.011575 0.00933 -0.0596505" rpy="0.0933550766 0.115138666 0.00538423264"/>
      <geometry><cylinder radius="0.05" length="0.20150684"/></geometry>
    </collision>
  </link>
  <link name="left_knee_link">
    <!-- MJCF lumped (knee + ankle A/B + rods), diaginertia rotated by its quat -->
    <inertial>
      <origin xyz="-0.00946428 -0.0182147 -0.135746" rpy="0 0 0"/>
      <mass value="2.37477"/>
      <inertia ixx="0.012525875" ixy="-3.94191306e-05" ixz="-0.000260744229" iyy="0.012807084" iyz="-0.000624028533" izz="0.00200085099"/>
    </inertial>
    <collision>
      <origin xyz="-0.0067814507 -0.00830085316 -0.124697722" rpy="-0.0664697353 0.0542098573 -0.00180276209"/>
      <geometry><cylinder radius="0.045" length="0.250315113"/></geometry>
    </collision>
  </link>
  <link name="left_ankle_pitch_link">
    <!-- URDF -->
    <inertial>
      <origin xyz="-0.000104 0 -0.00772" rpy="0 0 0"/>
      <mass value="0.071231"/>
      <inertia ixx="7e-06" ixy="0" ixz="0" iyy="1.2e-05" iyz="0" izz="7e-06"/>
    </inertial>
  </link>
  <link name="left_ankle_roll_link">
    <!-- MJCF lumped (foot + constraint A/B), diaginertia rotated by its quat -->
    <inertial>
      <origin xyz="0.0296647 0 -0.0326975" rpy="0 0 0"/>
      <mass value="0.481688"/>
      <inertia ixx="0.000238468608" ixy="0" ixz="9.07769902e-05" iyy="0.00121244" iyz="0" izz="0.00126135639"/>
    </inertial>
    <collision>
      <origin xyz="0.04 0 -0.035" rpy="0 0 0"/>
      <geometry><box size="0.18 0.05 0.015"/></geometry>
    </collision>
    <collision>
      <origin xyz="-0.04 0.025 -0.045" rpy="0 0 0"/>
      <geometry><sphere radius="0.01"/></geometry>
    </collision>
    <collision>
      <origin xyz="-0.04 -0.025 -0.045" rpy="0 0 0"/>
      <geometry><sphere radius="0.01"/></geometry>
    </collision>
    <collision>
      <origin xyz="0.115 0.025 -0.045" rpy="0 0 0"/>
      <geometry><sphere radius="0.01"/></geometry>
    </collision>
    <collision>
      <origin xyz="0.115 -0.025 -0.045" rpy="0 0 0"/>
      <geometry><sphere radius="0.01"/></geometry>
    </collision>
  </link>
  <link name="right_hip_pitch_link">
    <!-- URDF, mirrored -->
    <inertial>
      <origin xyz="-0.003907 -0.0415 -0.043716" rpy="0 0 0"/>
      <mass value="0.935482"/>
      <inertia ixx="0.001046" ixy="-2.2e-05" ixz="-3.1e-05" iyy="0.000943" iyz="-0.000145" izz="0.000624"/>
    </inertial>
  </link>
  <link name="right_hip_roll_link">
    <!-- URDF, mirrored -->
    <inertial>
      <origin xyz="-0.008002 0.00206 -0.032798" rpy="0 0 0"/>
      <mass value="0.207609"/>
      <inertia ixx="0.000246" ixy="1.3e-05" ixz="-5.6e-05" iyy="0.000231" iyz="1e-05" izz="0.000239"/>
    </inertial>
  </link>
  <link name="right_hip_yaw_link">
    <!-- URDF, mirrored -->
    <inertial>
      <origin xyz="-0.010059 0.004848 -0.093609" rpy="0 0 0"/>
      <mass value="1.73967"/>
      <inertia ixx="0.008099" ixy="0.000112" ixz="-0.001134" iyy="0.008338" iyz="0.00058" izz="0.001513"/>
    </inertial>
    <collision>
      <origin xyz="-0.011575 -0.00933 -0.0596505" rpy="-0.0933550766 0.115138666 -0.00538423264"/>
      <geometry><cylinder radius="0.05" length="0.20150684"/></geometry>
    </collision>
  </link>
  <link name="right_knee_link">
    <!-- MJCF lumped (knee + ankle A/B + rods), diaginertia rotated by its quat, mirrored -->
    <inertial>
      <origin xyz="-0.00946428 0.0182147 -0.135746" rpy="0 0 0"/>
      <mass value="2.37477"/>
      <inertia ixx="0.012525875" ixy="3.94191306e-05" ixz="-0.000260744229" iyy="0.012807084" iyz="0.000624028533" izz="0.00200085099"/>
    </inertial>
    <collision>
      <origin xyz="-0.0067814507 0.00830085316 -0.124697722" rpy="0.0664697353 0.0542098573 0.00180276209"/>
      <geometry><cylinder radius="0.045" length="0.250315113"/></geometry>
    </collision>
  </link>
  <link name="right_ankle_pitch_link">
    <!-- URDF, mirrored -->
    <inertial>
      <origin xyz="-0.000104 0 -0.00772" rpy="0 0 0"/>
      <mass value="0.071231"/>
      <inertia ixx="7e-06" ixy="0" ixz="0" iyy="1.2e-05" iyz="0" izz="7e-06"/>
    </inertial>
  </link>
  <link name="right_ankle_roll_link">
    <!-- MJCF lumped (foot + constraint A/B), diaginertia rotated by its quat, mirrored -->
    <inertial>
      <origin xyz="0.0296647 0 -0.0326975" rpy="0 0 0"/>
      <mass value="0.481688"/>
      <inertia ixx="0.000238468608" ixy="0" ixz="9.07769902e-05" iyy="0.00121244" iyz="0" izz="0.00126135639"/>
    </inertial>
    <collision>
      <origin xyz="0.04 0 -0.035" rpy="0 0 0"/>
      <geometry><box size="0.18 0.05 0.015"/></geometry>
    </collision>
    <collision>
      <origin xyz="-0.04 -0.025 -0.045" rpy="0 0 0"/>
      <geometry><sphere radius="0.01"/></geometry>
    </collision>
    <collision>
      <origin xyz="-0.04 0.025 -0.045" rpy="0 0 0"/>
      <geometry><sphere radius="0.01"/></geometry>
    </collision>
    <collision>
      <origin xyz="0.115 -0.025 -0.045" rpy="0 0 0"/>
      <geometry><sphere radius="0.01"/></geometry>
    </collision>
    <collision>
      <origin xyz="0.115 0.025 -0.045" rpy="0 0 0"/>
      <geometry><sphere radius="0.01"/></geometry>
    </collision>
  </link>
  <link name="waist_roll_link">
    <!-- MJCF -->
    <inertial>
      <origin xyz="0.030601 0 0.004788" rpy="0 0 0"/>
      <mass value="0.920736"/>
      <inertia ixx="0.000806000188" ixy="0" ixz="1.00000274e-06" iyy="0.000734" iyz="0" izz="0.000677999812"/>
    </inertial>
    <collision>
      <origin xyz="0.03 0 0.0375" rpy="0 0 0"/>
      <geometry><box size="0.1 0.12 0.065"/></geometry>
    </collision>
  </link>
  <link name="torso_link">
    <!-- MJCF torso_link (URDF waist_yaw + head_pitch + head_yaw lumped) -->
    <inertial>
      <origin xyz="0.000409289 -0.000333222 0.181216" rpy="0 0 0"/>
      <mass value="7.3387"/>
      <inertia ixx="0.110149378" ixy="-7.16018707e-05" ixz="-0.000302902258" iyy="0.100280487" iyz="-4.64106848e-05" izz="0.0271267349"/>
    </inertial>
    <collision>
      <origin xyz="-0.02 0 0.12" rpy="0 0 0"/>
      <geometry><box size="0.15 0.14 0.18"/></geometry>
    </collision>
    <collision>
      <origin xyz="-0.005 0 0.3654" rpy="0 0 0"/>
      <geometry><sphere radius="0.075"/></geometry>
    </collision>
  </link>
  <link name="left_shoulder_pitch_link">
    <!-- MJCF (diaginertia rotated by its inertial quat) -->
    <inertial>
      <origin xyz="0.00294386 0.0447687 -0.0228687" rpy="0 0 0"/>
      <mass value="0.83795"/>
      <inertia ixx="0.000660719943" ixy="-4.91984262e-06" ixz="1.58000128e-05" iyy="0.0006016999" iyz="5.55695692e-05" izz="0.000577410157"/>
    </inertial>
    <collision>
      <origin xyz="0 0.045 -0.02" rpy="0 0 0"/>
      <geometry><sphere radius="0.04"/></geometry>
    </collision>
  </link>
  <link name="left_shoulder_roll_link">
    <!-- MJCF (diaginertia rotated by its inertial quat) -->
    <inertial>
      <origin xyz="-0.037828 0.003967 -0.066496" rpy="0 0 0"/>
      <mass value="0.740212"/>
      <inertia ixx="0.000971000267" ixy="-4.00020884e-06" ixz="0.00010100006" iyy="0.00108900276" iyz="2.20007654e-05" izz="0.000572999974"/>
    </inertial>
    <collision>
      <origin xyz="-0.034225 0.00365 -0.071675" rpy="0.0177213894 0.00613392908 5.43524657e-05"/>
      <geometry><cylinder radius="0.03" length="0.0733628993"/></geometry>
    </collision>
  </link>
  <link name="left_shoulder_yaw_link">
    <!-- MJCF (diaginertia rotated by its inertial quat) -->
    <inertial>
      <origin xyz="0.013143 -0.004355 -0.072948" rpy="0 0 0"/>
      <mass value="0.738441"/>
      <inertia ixx="0.000828999854" ixy="1.49998777e-05" ixz="0.000108000419" iyy="0.000852000186" iyz="-3.499994e-05" izz="0.00046899996"/>
    </inertial>
    <collision>
      <origin xyz="0.0080955 0.0132305 -0.041429" rpy="0.309116471 -0.184038512 -0.0287525759"/>
      <geometry><cylinder radius="0.03" length="0.0884747487"/></geometry>
    </collision>
  </link>
  <link name="left_elbow_link">
    <!-- MJCF (diaginertia rotated by its inertial quat) -->
    <inertial>
      <origin xyz="0.072371 -0.024612 -0.011566" rpy="0 0 0"/>
      <mass value="0.759419"/>
      <inertia ixx="0.000550000039" ixy="0.000178999869" ixz="2.99995922e-05" iyy="0.000891999568" iyz="-1.69997629e-05" izz="0.000936000393"/>
    </inertial>
    <collision>
      <origin xyz="0.05609 -0.01501 -0.005851" rpy="-1.19910796 -1.29110682 0.950845508"/>
      <geometry><cylinder radius="0.028" length="0.116715421"/></geometry>
    </collision>
  </link>
  <link name="left_wrist_roll_link">
    <!-- MJCF (diaginertia rotated by its inertial quat) -->
    <inertial>
      <origin xyz="0.068045 -0.001688 0.001392" rpy="0 0 0"/>
      <mass value="0.324767"/>
      <inertia ixx="0.00015799964" ixy="2.30005218e-05" ixz="-9.99978986e-06" iyy="0.00071599975" iyz="4.00006801e-06" izz="0.00070499961"/>
    </inertial>
    <collision>
      <origin xyz="0.075 0 0" rpy="0 1.57079633 0"/>
      <geometry><cylinder radius="0.025" length="0.13"/></geometry>
    </collision>
  </link>
  <link name="right_shoulder_pitch_link">
    <!-- MJCF (diaginertia rotated by its inertial quat) -->
    <inertial>
      <origin xyz="0.00294386 -0.0447687 -0.0228687" rpy="0 0 0"/>
      <mass value="0.83795"/>
      <inertia ixx="0.000660719943" ixy="4.91984262e-06" ixz="1.58000128e-05" iyy="0.0006016999" iyz="-5.55695692e-05" izz="0.000577410157"/>
    </inertial>
    <collision>
      <origin xyz="0 -0.045 -0.02" rpy="0 0 0"/>
      <geometry><sphere radius="0.04"/></geometry>
    </collision>
  </link>
  <link name="right_shoulder_roll_link">
    <!-- MJCF (diaginertia rotated by its inertial quat) -->
    <inertial>
      <origin xyz="-0.037828 -0.003967 -0.066496" rpy="0 0 0"/>
      <mass value="0.740212"/>
      <inertia ixx="0.000971000267" ixy="4.00020884e-06" ixz="0.00010100006" iyy="0.00108900276" iyz="-2.20007654e-05" izz="0.000572999974"/>
    </inertial>
    <collision>
      <origin xyz="-0.034225 -0.00365 -0.071675" rpy="-0.0177213894 0.00613392908 -5.43524657e-05"/>
      <geometry><cylinder radius="0.03" length="0.0733628993"/></geometry>
    </collision>
  </link>
  <link name="right_shoulder_yaw_link">
    <!-- MJCF (diaginertia rotated by its inertial quat) -->
    <inertial>
      <origin xyz="0.013143 0.004355 -0.072948" rpy="0 0 0"/>
      <mass value="0.738441"/>
      <inertia ixx="0.000828999854" ixy="-1.49998777e-05" ixz="0.000108000419" iyy="0.000852000186" iyz="3.499994e-05" izz="0.00046899996"/>
    </inertial>
    <collision>
      <origin xyz="0.0080955 -0.0132305 -0.041429" rpy="-0.309116471 -0.184038512 0.0287525759"/>
      <geometry><cylinder radius="0.03" length="0.0884747487"/></geometry>
    </collision>
  </link>
  <link name="right_elbow_link">
    <!-- MJCF (diaginertia rotated by its inertial quat) -->
    <inertial>
      <origin xyz="0.072371 0.024612 -0.011566" rpy="0 0 0"/>
      <mass value="0.759419"/>
      <inertia ixx="0.000550000039" ixy="-0.000178999869" ixz="2.99995922e-05" iyy="0.000891999568" iyz="1.69997629e-05" izz="0.000936000393"/>
    </inertial>
    <collision>
      <origin xyz="0.05609 0.01501 -0.005851" rpy="1.19910796 -1.29110682 -0.950845508"/>
      <geometry><cylinder radius="0.028" length="0.116715421"/></geometry>
    </collision>
  </link>
  <link name="right_wrist_roll_link">
    <!-- MJCF (diaginertia rotated by its inertial quat) -->
    <inertial>
      <origin xyz="0.068045 0.001688 0.001392" rpy="0 0 0"/>
      <mass value="0.324767"/>
      <inertia ixx="0.00015799964" ixy="-2.30005218e-05" ixz="-9.99978986e-06" iyy="0.00071599975" iyz="-4.00006801e-06" izz="0.00070499961"/>
    </inertial>
    <collision>
      <origin xyz="0.075 0 0" rpy="0 1.57079633 0"/>
      <geometry><cylinder radius="0.025" length="0.13"/></geometry>
    </collision>
  </link>
  <joint name="left_hip_pitch_joint" type="revolute">
    <parent link="pelvis_link"/>
    <child link="left_hip_pitch_link"/>
    <origin xyz="0.0325 0.0704672 -0.0902351" rpy="-0.436332 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.932153" upper="2.548181" effort="60" velocity="18.8"/>
    <dynamics damping="0.001" friction="0.1"/>
  </joint>
  <joint name="left_hip_roll_joint" type="revolute">
    <parent link="left_hip_pitch_link"/>
    <child link="left_hip_roll_link"/>
    <origin xyz="0.0248 0.045 -0.053" rpy="0.436332 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.047198" upper="1.745329" effort="60" velocity="18.8"/>
    <dynamics damping="0.001" friction="0.1"/>
  </joint>
  <joint name="left_hip_yaw_joint" type="revolute">
    <parent link="left_hip_roll_link"/>
    <child link="left_hip_yaw_link"/>
    <origin xyz="-0.0194507 -0.0006 -0.0618" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.7402" upper="2.7402" effort="60" velocity="18.8"/>
    <dynamics damping="0.001" friction="0.1"/>
  </joint>
  <joint name="left_knee_joint" type="revolute">
    <parent link="left_hip_yaw_link"/>
    <child link="left_knee_link"/>
    <origin xyz="-0.02315 0.01866 -0.159301" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.174533" upper="2.426008" effort="60" velocity="18.8"/>
    <dynamics damping="0.001" friction="0.1"/>
  </joint>
  <joint name="left_ankle_pitch_joint" type="revolute">
    <parent link="left_knee_link"/>
    <child link="left_ankle_pitch_link"/>
    <origin xyz="-0.0168139 -0.0205811 -0.309175" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.87266" upper="0.57596" effort="50" velocity="30"/>
    <dynamics damping="0.001" friction="0.1"/>
  </joint>
  <joint name="left_ankle_roll_joint" type="revolute">
    <parent link="left_ankle_pitch_link"/>
    <child link="left_ankle_roll_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.2618" upper="0.2618" effort="50" velocity="30"/>
    <dynamics damping="0.001" friction="0.1"/>
  </joint>
  <joint name="right_hip_pitch_joint" type="revolute">
    <parent link="pelvis_link"/>
    <child link="right_hip_pitch_link"/>
    <origin xyz="0.0325 -0.0704672 -0.0902351" rpy="0.436332 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.932153" upper="2.548181" effort="60" velocity="18.8"/>
    <dynamics damping="0.001" friction="0.1"/>
  </joint>
  <joint name="right_hip_roll_joint" type="revolute">
    <parent link="right_hip_pitch_link"/>
    <child link="right_hip_roll_link"/>
    <origin xyz="0.0248 -0.045 -0.053" rpy="-0.436332 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.745329" upper="1.047198" effort="60" velocity="18.8"/>
    <dynamics damping="0.001" friction="0.1"/>
  </joint>
  <joint name="right_hip_yaw_joint" type="revolute">
    <parent link="right_hip_roll_link"/>
    <child link="right_hip_yaw_link"/>
    <origin xyz="-0.0194507 0.0006 -0.0618" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.7402" upper="2.7402" effort="60" velocity="18.8"/>
    <dynamics damping="0.001" friction="0.1"/>
  </joint>
  <joint name="right_knee_joint" type="revolute">
    <parent link="right_hip_yaw_link"/>
    <child link="right_knee_link"/>
    <origin xyz="-0.02315 -0.01866 -0.159301" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.17453" upper="2.426008" effort="60" velocity="18.8"/>
    <dynamics damping="0.001" friction="0.1"/>
  </joint>
  <joint name="right_ankle_pitch_joint" type="revolute">
    <parent link="right_knee_link"/>
    <child link="right_ankle_pitch_link"/>
    <origin xyz="-0.0168139 0.0205811 -0.309175" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.87266" upper="0.57596" effort="50" velocity="30"/>
    <dynamics damping="0.001" friction="0.1"/>
  </joint>
  <joint name="right_ankle_roll_joint" type="revolute">
    <parent link="right_ankle_pitch_link"/>
    <child link="right_ankle_roll_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.261799" upper="0.261799" effort="50" velocity="30"/>
    <dynamics damping="0.001" friction="0.1"/>
  </joint>
  <joint name="waist_roll_joint" type="fixed">
    <!-- waist_roll (x) fixed at 0 -->
    <parent link="pelvis_link"/>
    <child link="waist_roll_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <joint name="waist_yaw_joint" type="fixed">
    <!-- waist_yaw (z) fixed at 0 -->
    <parent link="waist_roll_link"/>
    <child link="torso_link"/>
    <origin xyz="0.0325 0 0.049" rpy="0 0 0"/>
  </joint>
  <joint name="left_shoulder_pitch_joint" type="fixed">
    <!-- shoulder_pitch axis [0, 1, 0] fixed at HOME +0.35 rad (body frame quat (w,x,y,z)=[0.99144, 0.130561, 0, 0]) -->
    <parent link="torso_link"/>
    <child link="left_shoulder_pitch_link"/>
    <origin xyz="0 0.085688 0.19749" rpy="0.277937758 0.337583134 0.0942212945"/>
  </joint>
  <joint name="left_shoulder_roll_joint" type="fixed">
    <!-- shoulder_roll axis [1, 0, 0] fixed at HOME +0.18 rad (body frame quat (w,x,y,z)=[0.99144, -0.130561, 0, 0]) -->
    <parent link="left_shoulder_pitch_link"/>
    <child link="left_shoulder_roll_link"/>
    <origin xyz="0.03445 0.047132 -0.025693" rpy="-0.0818696769 0 0"/>
  </joint>
  <joint name="left_shoulder_yaw_joint" type="fixed">
    <!-- shoulder_yaw axis [0, 0, 1] fixed at HOME +0.00 rad (body frame quat (w,x,y,z)=[1, 0, 0, 0]) -->
    <parent link="left_shoulder_roll_link"/>
    <child link="left_shoulder_yaw_link"/>
    <origin xyz="-0.03445 0.0043 -0.10835" rpy="0 0 0"/>
  </joint>
  <joint name="left_elbow_joint" type="fixed">
    <!-- elbow axis [0, 1, 0] fixed at HOME +0.87 rad (body frame quat (w,x,y,z)=[1, 0, 0, 0]) -->
    <parent link="left_shoulder_yaw_link"/>
    <child link="left_elbow_link"/>
    <origin xyz="0.016191 0.026461 -0.082858" rpy="0 0.87 0"/>
  </joint>
  <joint name="left_wrist_roll_joint" type="fixed">
    <!-- wrist_roll axis [1, 0, 0] fixed at HOME +0.00 rad (body frame quat (w,x,y,z)=[1, 0, 0, 0]) -->
    <parent link="left_elbow_link"/>
    <child link="left_wrist_roll_link"/>
    <origin xyz="0.11218 -0.03002 -0.011702" rpy="0 0 0"/>
  </joint>
  <joint name="right_shoulder_pitch_joint" type="fixed">
    <!-- shoulder_pitch axis [0, 1, 0] fixed at HOME +0.35 rad (body frame quat (w,x,y,z)=[0.99144, -0.130561, 0, 0]) -->
    <parent link="torso_link"/>
    <child link="right_shoulder_pitch_link"/>
    <origin xyz="0 -0.085688 0.19749" rpy="-0.277937758 0.337583134 -0.0942212945"/>
  </joint>
  <joint name="right_shoulder_roll_joint" type="fixed">
    <!-- shoulder_roll axis [1, 0, 0] fixed at HOME -0.18 rad (body frame quat (w,x,y,z)=[0.99144, 0.130561, 0, 0]) -->
    <parent link="right_shoulder_pitch_link"/>
    <child link="right_shoulder_roll_link"/>
    <origin xyz="0.03445 -0.047132 -0.025693" rpy="0.0818696769 0 0"/>
  </joint>
  <joint name="right_shoulder_yaw_joint" type="fixed">
    <!-- shoulder_yaw axis [0, 0, 1] fixed at HOME +0.00 rad (body frame quat (w,x,y,z)=[1, 0, 0, 0]) -->
    <parent link="right_shoulder_roll_link"/>
    <child link="right_shoulder_yaw_link"/>
    <origin xyz="-0.03445 -0.0043 -0.10835" rpy="0 0 0"/>
  </joint>
  <joint name="right_elbow_joint" type="fixed">
    <!-- elbow axis [0, 1, 0] fixed at HOME +0.87 rad (body frame quat (w,x,y,z)=[1, 0, 0, 0]) -->
    <parent link="right_shoulder_yaw_link"/>
    <child link="right_elbow_link"/>
    <origin xyz="0.016191 -0.026461 -0.082858" rpy="0 0.87 0"/>
  </joint>
  <joint name="right_wrist_roll_joint" type="fixed">
    <!-- wrist_roll axis [1, 0, 0] fixed at HOME +0.00 rad (body frame quat (w,x,y,z)=[1, 0, 0, 0]) -->
    <parent link="right_elbow_link"/>
    <child link="right_wrist_roll_link"/>
    <origin xyz="0.11218 0.03002 -0.011702" rpy="0 0 0"/>
  </joint>
</robot>
