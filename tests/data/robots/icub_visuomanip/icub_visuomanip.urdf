<robot name="iCub">
  <link name="world"/>
  <link name="root_link">
    <inertial>
      <origin xyz="0.0248821 0.000103947 -0.0440806" rpy="1.57079632679 0 -1.57079632679"/>
      <mass value="5.09143"/>
      <inertia ixx="0.0139679" ixy="-5.93488e-06" ixz="-1.55458e-05" iyy="0.0202112" iyz="-0.00170968" izz="0.0249124"/>
    </inertial>
    <visual>
      <origin xyz="-0.0364 0 0.032" rpy="1.57079632679 0 -1.57079632679"/>
      <geometry>
        <mesh filename="package://iCub/meshes/simmechanics/sim_sea_2-5_root_link_prt-binary.stl" scale="0.001 0.001 0.001"/>
      </geometry>
      <material name="root_link_color">
        <color rgba="0.9 0.9 0.9 1"/>
      </material>
    </visual>
    <collision>
      <origin xyz="-0.0364 0 0.032" rpy="1.57079632679 0 -1.57079632679"/>
      <geometry>
        <mesh filename="package://iCub/meshes/simmechanics/sim_sea_2-5_root_link_prt-binary.stl" scale="0.001 0.001 0.001"/>
      </geometry>
    </collision>
  </link>
  <joint name="world_to_root_link_joint" type="fixed">
    <axis xyz="0.0 0.0 1.0"/>
    <parent link="world"/>
    <child link="root_link"/>
  </joint>
  <link name="r_hip_1">
    <inertial>
      <origin xyz="-0.0005145 -0.0380753 -7.1e-05" rpy="1.57079632679 0 1.57079632679"/>
      <mass value="0.919978"/>
      <inertia ixx="0.000404268" ixy="-1.26852e-06" ixz="1.11055e-06" iyy="0.000574741" iyz="-7.69474e-07" izz="0.000580025"/>
    </inertial>
    <visual>
      <origin xyz="0.0428515000001 0.026 0.151913" rpy="1.57079632679 0 1.57079632679"/>
      <geometry>
        <mesh filename="package://iCub/meshes/simmechanics/sim_sea_2-5_r_hip_1_prt-binary.stl" scale="0.001 0.001 0.001"/>
      </geometry>
      <material name="r_hip_1_color">
        <color rgba="0.9 0.9 0.9 1"/>
      </material>
    </visual>
    <collision>
      <origin xyz="0.0428515000001 0.026 0.151913" rpy="1.57079632679 0 1.57079632679"/>
      <geometry>
        <mesh filename="package://iCub/meshes/simmechanics/sim_sea_2-5_r_hip_1_prt-binary.stl" scale="0.001 0.001 0.001"/>
      </geometry>
    </collision>
  </link>
  <joint name="r_hip_pitch" type="revolute">
    <origin xyz="0.0064515 0.026 -0.119913" rpy="0 0 -3.14159265359"/>
    <axis xyz="-2.22044604925e-16 -1.0 0.0"/>
    <parent link="root_link"/>
    <child link="r_hip_1"/>
    <limit effort="55.5" lower="-0.785398163397" upper="2.33874119767" velocity="5.1"/>
    <dynamics damping="1.0" friction="0.0"/>
  </joint>
  <link name="r_hip_2">
    <inertial>
      <origin xyz="-0.0009315 8.09999999998e-06 -0.044809" rpy="1.57079632679 0 1.57079632679"/>
      <mass value="0.413242"/>
      <inertia ixx="0.00046914" ixy="-4.76597e-08" ixz="7.12496e-08" iyy="0.000277108" iyz="3.3401e-06" izz="0.000303891"/>
    </inertial>
    <visual>
      <origin xyz="0.0428514998094 0.0701 0.151913" rpy="1.57079632679 0 1.57079632679"/>
      <geometry>
        <mesh filename="package://iCub/meshes/simmechanics/sim_sea_2-5_r_hip_2_prt-binary.stl" scale="0.001 0.001 0.001"/>
      </geometry>
      <material name="r_hip_2_color">
        <color rgba="0.9 0.9 0.9 1"/>
      </material>
    </visual>
    <collision>
      <origin xyz="0.0428514998094 0.0701 0.151913" rpy="1.57079632679 0 1.57079632679"/>
      <geometry>
        <mesh filename="package://iCub/meshes/simmechanics/sim_sea_2-5_r_hip_2_prt-binary.stl" scale="0.001 0.001 0.001"/>
      </geometry>
    </collision>
  </link>
  <joint name="r_hip_roll" type="revolute">
    <origin xyz="0 -0.0441 0" rpy="0 0 0"/>
    <axis xyz="-1.0 0.0 -2.22044604925e-16"/>
    <parent link="r_hip_1"/>
    <child link="r_hip_2"/>
    <limit effort="37.0" lower="-0.349065850399" upper="2.09439510239" velocity="7.64"/>
    <dynamics damping="1.0" friction="0.0"/>
  </joint>
  <link name="r_hip_3">
    <inertial>
      <origin xyz="-0.000123 -0.0002823 0.008718" rpy="-1.57079632679 0 -1.57079632679"/>
      <mass value="0.126212"/>
      <inertia ixx="0.01" ixy="2.67901e-07" ixz="-4.41463e-09" iyy="0.01" iyz="3.32338e-08" izz="0.01"/>
    </inertial>
    <visual>
      <origin xyz="0.0437090152 -0.0700999919 -0.226213" rpy="-1.57079632679 0 -1.57079632679"/>
      <geometry>
        <mesh filename="package://iCub/meshes/simmechanics/sim_sea_2-5_r_upper_thigh_prt-binary.stl" scale="0.001 0.001 0.001"/>
      </geometry>
      <material name="r_hip_3_color">
        <color rgba="0.635 0.137 0.114 1"/>
      </material>
    </visual>
    <collision>
      <origin xyz="0.0437090152 -0.0700999919 -0.226213" rpy="-1.57079632679 0 -1.57079632679"/>
      <geometry>
        <mesh filename="package://iCub/meshes/simmechanics/sim_sea_2-5_r_upper_thigh_prt-binary.stl" scale="0.001 0.001 0.001"/>
      </geometry>
    </collision>
  </link>
  <joint name="r_leg_ft_sensor" type="fixed">
    <origin xyz="-0.0009363 1.39e-05 -0.0743" rpy="3.14159265359 0 0"/>
    <parent link="r_hip_2"/>
    <child link="r_hip_3"/>
    <dynamics damping="0.1"/>
  </joint>
  <link name="r_upper_leg">
    <inertial>
      <origin xyz="0.0034 -2.91e-05 -0.078954" rpy="1.57079632679 0 1.57079632679"/>
      <mass value="1.8035"/>
      <inertia ixx="0.00647751422999" ixy="0.000129579429588" ixz="5.48205094739e-06" iyy="0.0014593786411" iyz="-0.000136613086875" izz="0.00646720823813"/>
    </inertial>
    <visual>
      <origin xyz="0.0437090152 0.0700999919 0.240813" rpy="1.57079632679 0 1.57079632679"/>
      <geometry>
        <mesh filename="package://iCub/meshes/simmechanics/sim_sea_2-5_r_thigh_prt-binary.stl" scale="0.001 0.001 0.001"/>
      </geometry>
      <material name="r_upper_leg_color">
        <color rgba="0.635 0.137 0.114 1"/>
      </material>
    </visual>
    <collision>
      <origin xyz="0.0437090152 0.0700999919 0.240813" rpy="1.57079632679 0 1.57079632679"/>
      <geometry>
        <mesh filename="package://iCub/meshes/simmechanics/sim_sea_2-5_r_thigh_prt-binary.stl" scale="0.001 0.001 0.001"/>
      </geometry>
    </collision>
  </link>
  <joint name="r_hip_yaw" type="revolute">
    <origin xyz="0 0 0.0144" rpy="-3.14159265359 0 0"/>
    <axis xyz="0.0 -2.22044604925e-16 -1.0"/>
    <parent link="r_hip_3"/>
    <child link="r_upper_leg"/>
    <limit effort="37.0" lower="-1.3962634016" upper="1.3962634016" velocity="7.64"/>
    <dynamics damping="1.0" friction="0.0"/>
  </joint>
  <link name="r_upper_leg_dh_frame"/>
  <joint name="r_upper_leg_dh_frame_fixed_joint" type="fixed">
    <origin xyz="0 0 -0.145825" rpy="1.57079632679 0 0"/>
    <parent link="r_upper_leg"/>
    <child link="r_upper_leg_dh_frame"/>
    <dynamics damping="0.1"/>
  </joint>
  <link name="r_lower_leg">
    <inertial>
      <origin xyz="0.0012364 -0.0035131 -0.088794" rpy="1.57079632679 0 1.57079632679"/>
      <mass value="1.472"/>
      <inertia ixx="0.00423993167478" ixy="0.000228814548854" ixz="-5.55646459453e-05" iyy="0.00152095043447" iyz="-0.000264132979243" izz="0.00457358584206"/>
    </inertial>
    <visual>
      <origin xyz="0.0437090152 0.070099992 0.386638" rpy="1.57079632679 0 1.57079632679"/>
      <geometry>
        <mesh filename="package://iCub/meshes/simmechanics/sim_sea_2-5_r_shank_prt-binary.stl" scale="0.001 0.001 0.001"/>
      </geometry>
      <material name="r_lower_leg_color">
        <color rgba="0.635 0.137 0.114 1"/>
      </material>
    </visual>
    <collision>
      <origin xyz="0.0437090152 0.070099992 0.386638" rpy="1.57079632679 0 1.57079632679"/>
      <geometry>
        <mesh filename="package://iCub/meshes/simmechanics/sim_sea_2-5_r_shank_prt-binary.stl" scale="0.001 0.001 0.001"/>
      </geometry>
    </collision>
  </link>
  <joint name="r_knee" type="revolute">
    <origin xyz="0 0 -0.145825" rpy="0 0 0"/>
    <axis xyz="-2.22044604925e-16 -1.0 0.0"/>
    <parent link="r_upper_leg"/>
    <child link="r_lower_leg"/>
    <limit effort="37.0" lower="-2.16420827247" upper="0.0698131700798" velocity="7.64"/>
    <dynamics damping="1.0" friction="0.0"/>
  </joint>
  <link name="r_ankle_1">
    <inertial>
      <origin xyz="0.0151436 -0.0008686 4.2e-05" rpy="1.57079632679 0 1.57079632679"/>
      <mass value="0.6803"/>
      <inertia ixx="0.000404618848932" ixy="7.49819286945e-07" ixz="-3.01349467691e-05" iyy="0.000448633654664" iyz="2.5726697409e-06" izz="0.000308235939139"/>
    </inertial>
    <visual>
      <origin xyz="0.0437090152 0.070099992 0.587138" rpy="1.57079632679 0 1.57079632679"/>
      <geometry>
        <mesh filename="package://iCub/meshes/simmechanics/sim_sea_2-5_r_ankle_prt-binary.stl" scale="0.001 0.001 0.001"/>
      </geometry>
      <material name="r_ankle_1_color">
        <color rgba="0.9 0.9 0.9 1"/>
      </material>
    </visual>
    <collision>
      <origin xyz="0.0437090152 0.070099992 0.587138" rpy="1.57079632679 0 1.57079632679"/>
      <geometry>
        <mesh filename="package://iCub/meshes/simmechanics/sim_sea_2-5_r_ankle_prt-binary.stl" scale="0.001 0.001 0.001"/>
      </geometry>
    </collision>
  </link>
  <joint name="r_ankle_pitch" type="revolute">
    <origin xyz="0 0 -0.2005" rpy="0 0 0"/>
    <axis xyz="2.22044604925e-16 1.0 0.0"/>
    <parent link="r_lower_leg"/>
    <child link="r_ankle_1"/>
    <limit effort="37.0" lower="-0.610865238198" upper="0.610865238198" velocity="7.64"/>
    <dynamics damping="1.0" friction="0.0"/>
  </joint>
  <link name="r_ankle_2">
    <inertial>
      <origin xyz="0.0011446 3.59999999999e-06 -0.03852" rpy="1.57079632679 0 1.57079632679"/>
      <mass value="0.265122"/>
      <inertia ixx="0.01" ixy="-4.74606e-08" ixz="4.94571e-08" iyy="0.01" iyz="-4.29975e-06" izz="0.01"/>
    </inertial>
    <visual>
      <origin xyz="0.0437877996186 0.0700861001907 0.587138" rpy="1.57079632679 0 1.57079632679"/>
      <geometry>
        <mesh filename="package://iCub/meshes/simmechanics/sim_sea_2-5_r_foot_prt-binary.stl" scale="0.001 0.001 0.001"/>
      </geometry>
      <material name="r_ankle_2_color">
        <color rgba="0.9 0.9 0.9 1"/>
      </material>
    </visual>
    <collision>
      <origin xyz="0.0437877996186 0.0700861001907 0.587138" rpy="1.57079632679 0 1.57079632679"/>
      <geometry>
        <mesh filename="package://iCub/meshes/simmechanics/sim_sea_2-5_r_foot_prt-binary.stl" scale="0.001 0.001 0.001"/>
      </geometry>
    </collision>
  </link>
  <joint name="r_ankle_roll" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="-1.0 0.0 -2.22044604925e-16"/>
    <parent link="r_ankle_1"/>
    <child link="r_ankle_2"/>
    <limit effort="37.0" lower="-0.436332312999" upper="0.436332312999" velocity="7.64"/>
    <dynamics damping="1.0" friction="0.0"/>
  </joint>
  <link name="r_foot">
    <inertial>
      <origin xyz="0.0336001 0.0053719 -0.001147" rpy="-1.57079632679 0 -1.57079632679"/>
      <mass value="0.382866"/>
      <inertia ixx="0.00120946" ixy="3.74585e-07" ixz="-5.78759e-05" iyy="0.00141439" iyz="-7.80325e-06" izz="0.000273599"/>
    </inertial>
    <visual>
      <origin xyz="0.047209015 -0.070099992 -0.647438000286" rpy="-1.57079632679 0 -1.57079632679"/>
      <geometry>
        <mesh filename="package://iCub/meshes/simmechanics/sim_sea_2-5_r_sole_prt-binary.stl" scale="0.001 0.001 0.001"/>
      </geometry>
      <material name="r_foot_color">
        <color rgba="0.635 0.137 0.114 1"/>
      </material>
    </visual>
    <collision>
      <origin xyz="0.03 0.005 0.014" rpy="0.0 0.0 0.0"/>
      <geometry>
        <box size="0.16 0.072 0.001"/>
      </geometry>
    </collision>
  </link>
  <joint name="r_foot_ft_sensor" type="fixed">
    <origin xyz="-0.0035 0 -0.0605" rpy="3.14159265359 0 0"/>
    <parent link="r_ankle_2"/>
    <child link="r_foot"/>
    <dynamics damping="0.1"/>
  </joint>
  <link name="l_hip_1">
    <inertial>
      <origin xyz="-0.0005108 0.0380923 -8.3e-05" rpy="1.57079632679 0 1.57079632679"/>
      <mass value="0.919725"/>
      <inertia ixx="0.000404539" ixy="1.18502e-06" ixz="-9.64514e-07" iyy="0.000573315" iyz="-1.06028e-06" izz="0.000578982"/>
    </inertial>
    <visual>
      <origin xyz="0.0428515000001 -0.026 0.151913" rpy="1.57079632679 0 1.57079632679"/>
      <geometry>
        <mesh filename="package://iCub/meshes/simmechanics/sim_sea_2-5_l_hip_1_prt-binary.stl" scale="0.001 0.001 0.001"/>
      </geometry>
      <material name="l_hip_1_color">
        <color rgba="0.9 0.9 0.9 1"/>
      </material>
    </visual>
    <collision>
      <origin xyz="0.0428515000001 -0.026 0.151913" rpy="1.57079632679 0 1.57079632679"/>
      <geometry>
        <mesh filename="package://iCub/meshes/simmechanics/sim_sea_2-5_l_hip_1_prt-binary.stl" scale="0.001 0.001 0.001"/>
      </geometry>
    </collision>
  </link>
  <joint name="l_hip_pitch" type="revolute">
    <origin xyz="0.0064515 -0.026 -0.119913" rpy="0 0 -3.14159265359"/>
    <axis xyz="-2.22044604925e-16 -1.0 0.0"/>
    <parent link="root_link"/>
    <child link="l_hip_1"/>
    <limit effort="55.5" lower="-0.785398163397" upper="2.33874119767" velocity="5.1"/>
    <dynamics damping="1.0" friction="0.0"/>
  </joint>
  <link name="l_hip_2">
    <inertial>
      <origin xyz="-0.0011063 1.73e-05 -0.044574" rpy="1.57079632679 0 1.57079632679"/>
      <mass value="0.415987"/>
      <inertia ixx="0.000475741" ixy="2.89355e-07" ixz="-6.72876e-08" iyy="0.000279828" iyz="6.7417e-06" izz="0.000307828"/>
    </inertial>
    <visual>
      <origin xyz="0.0428514998093 -0.0701 0.151913" rpy="1.57079632679 0 1.57079632679"/>
      <geometry>
        <mesh filename="package://iCub/meshes/simmechanics/sim_sea_2-5_l_hip_2_prt-binary.stl" scale="0.001 0.001 0.001"/>
      </geometry>
      <material name="l_hip_2_color">
        <color rgba="0.9 0.9 0.9 1"/>
      </material>
    </visual>
    <collision>
      <origin xyz="0.0428514998093 -0.0701 0.151913" rpy="1.57079632679 0 1.57079632679"/>
      <geometry>
        <mesh filename="package://iCub/meshes/simmechanics/sim_sea_2-5_l_hip_2_prt-binary.stl" scale="0.001 0.001 0.001"/>
      </geometry>
    </collision>
  </link>
  <joint name="l_hip_roll" type="revolute">
    <origin xyz="0 0.0441 0" rpy="0 0 0"/>
    <axis xyz="1.0 0.0 2.22044604925e-16"/>
    <parent link="l_hip_1"/>
    <child link="l_hip_2"/>
    <limit effort="37.0" lower="-0.349065850399" upper="2.09439510239" velocity="7.64"/>
    <dynamics damping="1.0" friction="0.0"/>
  </joint>
  <link name="l_hip_3">
    <inertial>
      <origin xyz="-0.0001229 -0.0002823 0.008718" rpy="-1.57079632679 0 -1.57079632679"/>
      <mass value="0.126212"/>
      <inertia ixx="0.01" ixy="2.67901e-07" ixz="-4.41463e-09" iyy="0.01" iyz="3.32338e-08" izz="0.01"/>
    </inertial>
    <visual>
      <origin xyz="0.0437090614 0.0701000246 -0.226213" rpy="-1.57079632679 0 -1.57079632679"/>
      <geometry>
        <mesh filename="package://iCub/meshes/simmechanics/sim_sea_2-5_l_upper_thigh_prt-binary.stl" scale="0.001 0.001 0.001"/>
      </geometry>
      <material name="l_hip_3_color">
        <color rgba="0.635 0.137 0.114 1"/>
      </material>
    </visual>
    <collision>
      <origin xyz="0.0437090614 0.0701000246 -0.226213" rpy="-1.57079632679 0 -1.57079632679"/>
      <geometry>
        <mesh filename="package://iCub/meshes/simmechanics/sim_sea_2-5_l_upper_thigh_prt-binary.stl" scale="0.001 0.001 0.001"/>
      </geometry>
    </collision>
  </link>
  <joint name="l_leg_ft_sensor" type="fixed">
    <origin xyz="-0.0008302 7.52e-05 -0.0743" rpy="3.14159265359 0 0"/>
    <parent link="l_hip_2"/>
    <child link="l_hip_3"/>
    <dynamics damping="0.1"/>
  </joint>
  <link name="l_upper_leg">
    <inertial>
      <origin xyz="0.0033869 0.0001018 -0.078916" rpy="1.57079632679 0 1.57079632679"/>
      <mass value="1.8084"/>
      <inertia ixx="0.00648512673084" ixy="-0.00012421121424" ixz="-3.97399421479e-06" iyy="0.00146250529833" iyz="-0.00013681806888" izz="0.00647619242046"/>
    </inertial>
    <visual>
      <origin xyz="0.0437090614 -0.0701000246 0.240813" rpy="1.57079632679 0 1.57079632679"/>
      <geometry>
        <mesh filename="package://iCub/meshes/simmechanics/sim_sea_2-5_l_thigh_prt-binary.stl" scale="0.001 0.001 0.001"/>
      </geometry>
      <material name="l_upper_leg_color">
        <color rgba="0.635 0.137 0.114 1"/>
      </material>
    </visual>
    <collision>
      <origin xyz="0.0437090614 -0.0701000246 0.240813" rpy="1.57079632679 0 1.57079632679"/>
      <geometry>
        <mesh filename="package://iCub/meshes/simmechanics/sim_sea_2-5_l_thigh_prt-binary.stl" scale="0.001 0.001 0.001"/>
      </geometry>
    </collision>
  </link>
  <joint name="l_hip_yaw" type="revolute">
    <origin xyz="0 0 0.0144" rpy="-3.14159265359 0 0"/>
    <axis xyz="0.0 2.22044604925e-16 1.0"/>
    <parent link="l_hip_3"/>
    <child link="l_upper_leg"/>
    <limit effort="37.0" lower="-1.3962634016" upper="1.3962634016" velocity="7.64"/>
    <dynamics damping="1.0" friction="0.0"/>
  </joint>
  <link name="l_upper_leg_dh_frame"/>
  <joint name="l_upper_leg_dh_frame_fixed_joint" type="fixed">
    <origin xyz="0 0 -0.145825" rpy="1.57079632679 0 0"/>
    <parent link="l_upper_leg"/>
    <child link="l_upper_leg_dh_frame"/>
    <dynamics damping="0.1"/>
  </joint>
  <link name="l_lower_leg">
    <inertial>
      <origin xyz="0.0009998 0.0034969 -0.088567" rpy="1.57079632679 0 1.57079632679"/>
      <mass value="1.4724"/>
      <inertia ixx="0.00423698606499" ixy="-0.000239615181423" ixz="6.76166218238e-05" iyy="0.00152221313636" iyz="-0.00023314283575" izz="0.00457007183207"/>
    </inertial>
    <visual>
      <origin xyz="0.0437090614 -0.0701000248 0.386638" rpy="1.57079632679 0 1.57079632679"/>
      <geometry>
        <mesh filename="package://iCub/meshes/simmechanics/sim_sea_2-5_l_shank_prt-binary.stl" scale="0.001 0.001 0.001"/>
      </geometry>
      <material name="l_lower_leg_color">
        <color rgba="0.635 0.137 0.114 1"/>
      </material>
    </visual>
    <collision>
      <origin xyz="0.0437090614 -0.0701000248 0.386638" rpy="1.57079632679 0 1.57079632679"/>
      <geometry>
        <mesh filename="package://iCub/meshes/simmechanics/sim_sea_2-5_l_shank_prt-binary.stl" scale="0.001 0.001 0.001"/>
      </geometry>
    </collision>
  </link>
  <joint name="l_knee" type="revolute">
    <origin xyz="0 0 -0.145825" rpy="0 0 0"/>
    <axis xyz="-2.22044604925e-16 -1.0 0.0"/>
    <parent link="l_upper_leg"/>
    <child link="l_lower_leg"/>
    <limit effort="37.0" lower="-2.16420827247" upper="0.0698131700798" velocity="7.64"/>
    <dynamics damping="1.0" friction="0.0"/>
  </joint>
  <link name="l_ankle_1">
    <inertial>
      <origin xyz="0.0151531 0.000902 4.2e-05" rpy="1.57079632679 0 1.57079632679"/>
      <mass value="0.6798"/>
      <inertia ixx="0.000404474297345" ixy="-1.13226038781e-06" ixz="3.04665105776e-05" iyy="0.00044788735407" iyz="2.57265834141e-06" izz="0.000307603045377"/>
    </inertial>
    <visual>
      <origin xyz="0.0437090614 -0.0701000248 0.587138" rpy="1.57079632679 0 1.57079632679"/>
      <geometry>
        <mesh filename="package://iCub/meshes/simmechanics/sim_sea_2-5_l_ankle_prt-binary.stl" scale="0.001 0.001 0.001"/>
      </geometry>
      <material name="l_ankle_1_color">
        <color rgba="0.9 0.9 0.9 1"/>
      </material>
    </visual>
    <collision>
      <origin xyz="0.0437090614 -0.0701000248 0.587138" rpy="1.57079632679 0 1.57079632679"/>
      <geometry>
        <mesh filename="package://iCub/meshes/simmechanics/sim_sea_2-5_l_ankle_prt-binary.stl" scale="0.001 0.001 0.001"/>
      </geometry>
    </collision>
  </link>
  <joint name="l_ankle_pitch" type="revolute">
    <origin xyz="0 0 -0.2005" rpy="0 0 0"/>
    <axis xyz="2.22044604925e-16 1.0 0.0"/>
    <parent link="l_lower_leg"/>
    <child link="l_ankle_1"/>
    <limit effort="37.0" lower="-0.610865238198" upper="0.610865238198" velocity="7.64"/>
    <dynamics damping="1.0" friction="0.0"/>
  </joint>
  <link name="l_ankle_2">
    <inertial>
      <origin xyz="0.0011447 3.59999999998e-06 -0.03852" rpy="1.57079632679 0 1.57079632679"/>
      <mass value="0.265122"/>
      <inertia ixx="0.01" ixy="-4.74606e-08" ixz="4.94571e-08" iyy="0.01" iyz="-4.29975e-06" izz="0.01"/>
    </inertial>
    <visual>
      <origin xyz="0.0436816996186 -0.0701752001908 0.587138" rpy="1.57079632679 0 1.57079632679"/>
      <geometry>
        <mesh filename="package://iCub/meshes/simmechanics/sim_sea_2-5_l_foot_prt-binary.stl" scale="0.001 0.001 0.001"/>
      </geometry>
      <material name="l_ankle_2_color">
        <color rgba="0.9 0.9 0.9 1"/>
      </material>
    </visual>
    <collision>
      <origin xyz="0.0436816996186 -0.0701752001908 0.587138" rpy="1.57079632679 0 1.57079632679"/>
      <geometry>
        <mesh filename="package://iCub/meshes/simmechanics/sim_sea_2-5_l_foot_prt-binary.stl" scale="0.001 0.001 0.001"/>
      </geometry>
    </collision>
  </link>
  <joint name="l_ankle_roll" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1.0 0.0 2.22044604925e-16"/>
    <parent link="l_ankle_1"/>
    <child link="l_ankle_2"/>
    <limit effort="37.0" lower="-0.436332312999" upper="0.436332312999" velocity="7.64"/>
    <dynamics damping="1.0" friction="0.0"/>
  </joint>
  <link name="l_foot">
    <inertial>
      <origin xyz="0.0336669 -0.0053735 -0.001164" rpy="-1.57079632679 0 -1.57079632679"/>
      <mass value="0.382968"/>
      <inertia ixx="0.00121242" ixy="-3.69533e-07" ixz="5.79273e-05" iyy="0.00141712" iyz="-7.64972e-06" izz="0.000273846"/>
    </inertial>
    <visual>
      <origin xyz="0.0472090612 0.0701000248 -0.647438000286" rpy="-1.57079632679 0 -1.57079632679"/>
      <geometry>
        <mesh filename="package://iCub/meshes/simmechanics/sim_sea_2-5_l_sole_prt-binary.stl" scale="0.001 0.001 0.001"/>
      </geometry>
      <material name="l_foot_color">
        <color rgba="0.635 0.137 0.114 1"/>
      </material>
    </visual>
    <collision>
      <origin xyz="0.03 -0.005 0.014" rpy="0.0 0.0 0.0"/>
      <geometry>
        <box size="0.16 0.072 0.001"/>
      </geometry>
    </collision>
  </link>
  <joint name="l_foot_ft_sensor" type="fixed">
    <origin xyz="-0.0035 0 -0.0605" rpy="3.14159265359 0 0"/>
    <parent link="l_ankle_2"/>
    <child link="l_foot"/>
    <dynamics damping="0.1"/>
  </joint>
  <link name="torso_1">
    <inertial>
      <origin xyz="0.0270921359 0.02914798 -0.0004398" rpy="0 0 0"/>
      <mass value="0.67144"/>
      <inertia ixx="0.00040911" ixy="-1.04522e-06" ixz="-1.02516e-06" iyy="0.000384141" iyz="6.50708e-06" izz="0.000299445"/>
    </inertial>
    <visual>
      <origin xyz="0.0270462998093 0.032 0.0364" rpy="0 0 0"/>
      <geometry>
        <mesh filename="package://iCub/meshes/simmechanics/sim_sea_2-5_lap_belt_1_prt-binary.stl" scale="0.001 0.001 0.001"/>
      </geometry>
      <material name="torso_1_color">
        <color rgba="0.9 0.9 0.9 1"/>
      </material>
    </visual>
    <collision>
      <origin xyz="0.0270462998093 0.032 0.0364" rpy="0 0 0"/>
      <geometry>
        <mesh filename="package://iCub/meshes/simmechanics/sim_sea_2-5_lap_belt_1_prt-binary.stl" scale="0.001 0.001 0.001"/>
      </geometry>
    </collision>
  </link>
  <joint name="torso_pitch" type="revolute">
    <origin xyz="0 0.0270463 0" rpy="1.57079632679 0 -1.57079632679"/>
    <axis xyz="1.0 0.0 0.0"/>
    <parent link="root_link"/>
    <child link="torso_1"/>
    <limit effort="50000" lower="-0.349065850399" upper="1.2217304764" velocity="50000"/>
    <dynamics damping="1.0" friction="0.0"/>
  </joint>
  <link name="torso_2">
    <inertial>
      <origin xyz="-0.000113507809265 0.0361525 0.0570963" rpy="0 0 0"/>
      <mass value="0.425685"/>
      <inertia ixx="0.000829234" ixy="2.37006e-08" ixz="9.25231e-08" iyy="0.000436517" iyz="-1.74814e-07" izz="0.000604802"/>
    </inertial>
    <visual>
      <origin xyz="0 0.1433 0.0386531" rpy="0 0 0"/>
      <geometry>
        <mesh filename="package://iCub/meshes/simmechanics/sim_sea_2-5_lap_belt_2_prt-binary.stl" scale="0.001 0.001 0.001"/>
      </geometry>
      <material name="torso_2_color">
        <color rgba="0.9 0.9 0.9 1"/>
      </material>
    </visual>
    <collision>
      <origin xyz="0 0.1433 0.0386531" rpy="0 0 0"/>
      <geometry>
        <mesh filename="package://iCub/meshes/simmechanics/sim_sea_2-5_lap_belt_2_prt-binary.stl" scale="0.001 0.001 0.001"/>
      </geometry>
    </collision>
  </link>
  <joint name="torso_roll" type="revolute">
    <origin xyz="0.0270462998093 0.032 -0.0573446" rpy="0 0 0"/>
    <axis xyz="0.0 0.0 -1.0"/>
    <parent link="torso_1"/>
    <child link="torso_2"/>
    <limit effort="50000" lower="-0.523598775598" upper="0.523598775598" velocity="50000"/>
    <dynamics damping="1.0" friction="0.0"/>
  </joint>
  <link name="chest">
    <inertial>
      <origin xyz="0.000188619190735 0.073091 -0.0472381" rpy="0 0 0"/>
      <mass value="7.638"/>
      <inertia ixx="0.0430324878618" ixy="2.91075388804e-05" ixz="0.000181985229949" iyy="0.0440835725548" iyz="-0.000429106409108" izz="0.0260563249911"/>
    </inertial>
    <visual>
      <origin xyz="0 0.0928 -0.024189" rpy="0 0 0"/>
      <geometry>
        <mesh filename="package://iCub/meshes/simmechanics/sim_sea_2-5_chest_bb_prt-binary.stl" scale="0.001 0.001 0.001"/>
      </geometry>
      <material name="chest_color">
        <color rgba="0.635 0.137 0.114 1"/>
      </material>
    </visual>
    <collision>
      <origin xyz="0 0.0928 -0.024189" rpy="0 0 0"/>
      <geometry>
        <mesh filename="package://iCub/meshes/simmechanics/sim_sea_2-5_chest_bb_prt-binary.stl" scale="0.001 0.001 0.001"/>
      </geometry>
    </collision>
  </link>
  <joint name="torso_yaw" type="revolute">
    <origin xyz="0 0.05 0.0628421" rpy="0 0 0"/>
    <axis xyz="0.0 -1.0 0.0"/>
    <parent link="torso_2"/>
    <child link="chest"/>
    <limit effort="50000" lower="-0.872664625997" upper="0.872664625997" velocity="50000"/>
    <dynamics damping="1.0" friction="0.0"/>
  </joint>
  <link name="r_shoulder_1">
    <inertial>
      <origin xyz="-0.0122656014133 3.2e-05 -0.00321064290449" rpy="0 0 0"/>
      <mass value="0.114862"/>
      <inertia ixx="0.01" ixy="-1.65173e-08" ixz="-3.55626e-06" iyy="0.01" iyz="-6.13337e-08" izz="0.01"/>
    </inertial>
    <visual>
      <origin xyz="0.0990079253076 0 -0.0265292487558" rpy="0 0 0"/>
      <geometry>
        <mesh filename="package://iCub/meshes/simmechanics/sim_sea_2-5_r_shoulder_1_prt-binary.stl" scale="0.001 0.001 0.001"/>
      </geometry>
      <material name="r_shoulder_1_color">
        <color rgba="0.9 0.9 0.9 1"/>
      </material>
    </visual>
    <collision>
      <origin xyz="0.0990079253076 0 -0.0265292487558" rpy="0 0 0"/>
      <geometry>
        <mesh filename="package://iCub/meshes/simmechanics/sim_sea_2-5_r_shoulder_1_prt-binary.stl" scale="0.001 0.001 0.001"/>
      </geometry>
    </collision>
  </link>
  <joint name="r_shoulder_pitch" type="revolute">
    <origin xyz="-0.120015999809 0.0928 0.0079693" rpy="0 -0.523598883792 3.14159265359"/>
    <axis xyz="-0.965925926173 0.0 0.258819275525"/>
    <parent link="chest"/>
    <child link="r_shoulder_1"/>
    <limit effort="50000" lower="-1.66678943565" upper="0.174532925199" velocity="50000"/>
    <dynamics damping="1.0" friction="0.0"/>
  </joint>
  <link name="r_shoulder_2">
    <inertial>
      <origin xyz="-0.0214141709438 0.000271725272551 -0.0194402344535" rpy="0 0 0"/>
      <mass value="0.238162"/>
      <inertia ixx="0.01" ixy="-1.12091e-07" ixz="1.02574e-05" iyy="0.01" iyz="1.19785e-06" izz="0.01"/>
    </inertial>
    <visual>
      <origin xyz="0.106587808568 2.31914715418e-07 -0.0407392121175" rpy="0 0 0"/>
      <geometry>
        <mesh filename="package://iCub/meshes/simmechanics/sim_sea_2-5_r_shoulder_2_prt-binary.stl" scale="0.001 0.001 0.001"/>
      </geometry>
      <material name="r_shoulder_2_color">
        <color rgba="0.9 0.9 0.9 1"/>
      </material>
    </visual>
    <collision>
      <origin xyz="0.106587808568 2.31914715418e-07 -0.0407392121175" rpy="0 0 0"/>
      <geometry>
        <mesh filename="package://iCub/meshes/simmechanics/sim_sea_2-5_r_shoulder_2_prt-binary.stl" scale="0.001 0.001 0.001"/>
      </geometry>
    </collision>
  </link>
  <joint name="r_shoulder_roll" type="revolute">
    <origin xyz="-0.00758046573227 0 0.0142102463639" rpy="-0.270597611583 -0.252680154648 -1.50155680035"/>
    <axis xyz="-0.258819 -2.77555756156e-17 -0.965926"/>
    <parent link="r_shoulder_1"/>
    <child link="r_shoulder_2"/>
    <limit effort="50000" lower="0.0" upper="2.80648943721" velocity="50000"/>
    <dynamics damping="1.0" friction="0.0"/>
  </joint>
  <link name="r_shoulder_3">
    <inertial>
      <origin xyz="-0.0267620766871 -6.99999999998e-06 0.0146999207713" rpy="0 0 0"/>
      <mass value="0.35913"/>
      <inertia ixx="0.01" ixy="3.60361e-07" ixz="4.94445e-05" iyy="0.01" iyz="2.65919e-07" izz="0.01"/>
    </inertial>
    <visual>
      <origin xyz="0.131933879164 0 -0.0353515667647" rpy="0 0 0"/>
      <geometry>
        <mesh filename="package://iCub/meshes/simmechanics/sim_sea_2-5_r_upper_arm_prt-binary.stl" scale="0.001 0.001 0.001"/>
      </geometry>
      <material name="r_shoulder_3_color">
        <color rgba="0.9 0.9 0.9 1"/>
      </material>
    </visual>
    <collision>
      <origin xyz="0.131933879164 0 -0.0353515667647" rpy="0 0 0"/>
      <geometry>
        <mesh filename="package://iCub/meshes/simmechanics/sim_sea_2-5_r_upper_arm_prt-binary.stl" scale="0.001 0.001 0.001"/>
      </geometry>
    </collision>
  </link>
  <joint name="r_shoulder_yaw" type="revolute">
    <origin xyz="-0.0253460713232 2.32750427306e-07 -0.00538764806457" rpy="-0.252689546175 0.0085186183214 0.067039889142"/>
    <axis xyz="0.965925843882 -2.22044604925e-16 -0.258818979447"/>
    <parent link="r_shoulder_2"/>
    <child link="r_shoulder_3"/>
    <limit effort="50000" lower="-0.645771823238" upper="1.3962634016" velocity="50000"/>
    <dynamics damping="1.0" friction="0.0"/>
  </joint>
  <link name="r_upper_arm">
    <inertial>
      <origin xyz="-0.006087 0.000126 0.0293121" rpy="0 1.30899700697 0"/>
      <mass value="0.745104"/>
      <inertia ixx="0.000509527" ixy="1.19292e-06" ixz="-1.17426e-05" iyy="0.000668487" iyz="1.13363e-06" izz="0.000599254"/>
    </inertial>
    <visual>
      <origin xyz="-0.015 0 -0.1933" rpy="0 1.30899700697 0"/>
      <geometry>
        <mesh filename="package://iCub/meshes/simmechanics/sim_sea_2-5_r_elbow_prt-binary.stl" scale="0.001 0.001 0.001"/>
      </geometry>
      <material name="r_upper_arm_color">
        <color rgba="0.635 0.137 0.114 1"/>
      </material>
    </visual>
    <collision>
      <origin xyz="-0.015 0 -0.1933" rpy="0 1.30899700697 0"/>
      <geometry>
        <mesh filename="package://iCub/meshes/simmechanics/sim_sea_2-5_r_elbow_prt-binary.stl" scale="0.001 0.001 0.001"/>
      </geometry>
    </collision>
  </link>
  <joint name="r_arm_ft_sensor" type="fixed">
    <origin xyz="-0.0508973017665 0 0.0291670296206" rpy="0 -1.30899700697 0"/>
    <parent link="r_shoulder_3"/>
    <child link="r_upper_arm"/>
    <dynamics damping="0.1"/>
  </joint>
  <link name="r_elbow_1">
    <inertial>
      <origin xyz="-0.00673912932843 0.0188019 -0.00465769236154" rpy="0 0 0"/>
      <mass value="0.267903"/>
      <inertia ixx="0.01" ixy="7.36974e-06" ixz="-1.04536e-05" iyy="0.01" iyz="3.92498e-06" izz="0.01"/>
    </inertial>
    <visual>
      <origin xyz="0.259390463317 0.0224999 -0.0850325886962" rpy="0 0 0"/>
      <geometry>
        <mesh filename="package://iCub/meshes/simmechanics/sim_sea_2-5_r_elbow_prosup_prt-binary.stl" scale="0.001 0.001 0.001"/>
      </geometry>
      <material name="r_elbow_1_color">
        <color rgba="0.9 0.9 0.9 1"/>
      </material>
    </visual>
    <collision>
      <origin xyz="0.259390463317 0.0224999 -0.0850325886962" rpy="0 0 0"/>
      <geometry>
        <mesh filename="package://iCub/meshes/simmechanics/sim_sea_2-5_r_elbow_prosup_prt-binary.stl" scale="0.001 0.001 0.001"/>
      </geometry>
    </collision>
  </link>
  <joint name="r_elbow" type="revolute">
    <origin xyz="0 -0.0224999 0.07926" rpy="0 1.30899700697 0"/>
    <axis xyz="2.22044604925e-16 1.0 0.0"/>
    <parent link="r_upper_arm"/>
    <child link="r_elbow_1"/>
    <limit effort="50000" lower="0.261799387799" upper="1.85004900711" velocity="50000"/>
    <dynamics damping="1.0" friction="0.0"/>
  </joint>
  <link name="r_forearm">
    <inertial>
      <origin xyz="-0.0404391133886 -0.000328 0.00532733448387" rpy="0 0 0"/>
      <mass value="0.6347"/>
      <inertia ixx="0.000370044" ixy="-1.65419e-06" ixz="0.00010538" iyy="0.000672279" iyz="1.1456e-06" izz="0.000553637"/>
    </inertial>
    <visual>
      <origin xyz="0.296886967375 0 -0.0795506015227" rpy="0 0 0"/>
      <geometry>
        <mesh filename="package://iCub/meshes/simmechanics/sim_sea_2-5_r_forearm_prt-binary.stl" scale="0.001 0.001 0.001"/>
      </geometry>
      <material name="r_forearm_color">
        <color rgba="0.635 0.137 0.114 1"/>
      </material>
    </visual>
    <collision>
      <origin xyz="0.296886967375 0 -0.0795506015227" rpy="0 0 0"/>
      <geometry>
        <mesh filename="package://iCub/meshes/simmechanics/sim_sea_2-5_r_forearm_prt-binary.stl" scale="0.001 0.001 0.001"/>
      </geometry>
    </collision>
  </link>
  <joint name="r_wrist_prosup" type="revolute">
    <origin xyz="-0.0384624299027 0.0224999 -0.00522316819403" rpy="0 0 0"/>
    <axis xyz="0.965925843882 -2.22044604925e-16 -0.258818979447"/>
    <parent link="r_elbow_1"/>
    <child link="r_forearm"/>
    <limit effort="50000" lower="-1.0471975512" upper="1.0471975512" velocity="50000"/>
    <dynamics damping="1.0" friction="0.0"/>
  </joint>
  <link name="r_forearm_dh_frame"/>
  <joint name="r_forearm_dh_frame_fixed_joint" type="fixed">
    <origin xyz="-0.102871102373 7.00000000002e-06 0.0275642213111" rpy="-0.261799319827 0 -1.57079632679"/>
    <parent link="r_forearm"/>
    <child link="r_forearm_dh_frame"/>
    <dynamics damping="0.1"/>
  </joint>
  <link name="r_wrist_1">
    <inertial>
      <origin xyz="0.000986101955547 -0.001176 0.00410132736724" rpy="0 0 0"/>
      <mass value="0.0362615"/>
      <inertia ixx="0.01" ixy="-3.10462e-08" ixz="-9.44554e-07" iyy="0.01" iyz="-1.59685e-07" izz="0.01"/>
    </inertial>
    <visual>
      <origin xyz="0.400392176248 -7.00000000009e-06 -0.104748304516" rpy="0 0 0"/>
      <geometry>
        <mesh filename="package://iCub/meshes/simmechanics/sim_sea_2-5_r_wrist_pitch_prt-binary.stl" scale="0.001 0.001 0.001"/>
      </geometry>
      <material name="r_wrist_1_color">
        <color rgba="0.9 0.9 0.9 1"/>
      </material>
    </visual>
    <collision>
      <origin xyz="0.400392176248 -7.00000000009e-06 -0.104748304516" rpy="0 0 0"/>
      <geometry>
        <mesh filename="package://iCub/meshes/simmechanics/sim_sea_2-5_r_wrist_pitch_prt-binary.stl" scale="0.001 0.001 0.001"/>
      </geometry>
    </collision>
  </link>
  <joint name="r_wrist_pitch" type="revolute">
    <origin xyz="-0.103505208873 7.00000000002e-06 0.0251977029936" rpy="0 0 0"/>
    <axis xyz="0.258818979447 0.0 0.965925843882"/>
    <parent link="r_forearm"/>
    <child link="r_wrist_1"/>
    <limit effort="50000" lower="-1.3962634016" upper="0.436332312999" velocity="50000"/>
    <dynamics damping="1.0" friction="0.0"/>
  </joint>
  <link name="r_hand">
    <inertial>
    <origin xyz="-0.064668163717 0.0056002 0.0226812940918" rpy="0 0 0"/>
    <mass value="0.248289"/>
    <inertia ixx="0.01" ixy="-2.3536e-06" ixz="3.61526e-05" iyy="0.01" iyz="2.07146e-05" izz="0.01"/>
    </inertial>
    <visual>
      <origin xyz="0.00271606739979117 -0.00155679999998751 -0.00248235390712302" rpy="-1.57079632679979 0.261799319827 2.0696157436707e-13"/>
      <geometry>
        <mesh filename="package://iCub/meshes/full_RightHandPalm.dae" scale="1.0 1.0 1.0"/>
      </geometry>
      <material name="r_hand_palm_color">
        <color rgba="0.1 0.1 0.1 1"/>
      </material>
    </visual>
    <visual>
      <origin xyz="-0.0576542978428 -0.0055568 0.0136938323083" rpy="-1.57079632679 -0.261799319827 3.14159265359"/>
      <geometry>
        <mesh filename="package://iCub/meshes/full_RightTopCover.dae" scale="0.001 0.001 0.001"/>
      </geometry>
      <material name="r_hand_top_color">
        <color rgba="0.1 0.1 0.1 1"/>
      </material>
    </visual>
    <collision>
      <origin xyz="0.00271606739979117 -0.00155679999998751 -0.00248235390712302" rpy="-1.57079632679979 0.261799319827 2.0696157436707e-13"/>
      <geometry>
        <mesh filename="package://iCub/meshes/col_RightHandPalm.dae" scale="1.0 1.0 1.0"/>
      </geometry>
    </collision>
  </link>
  <joint name="r_wrist_yaw" type="revolute">
    <origin xyz="0.000634106499644 -0.0194999 0.00236651831751" rpy="0 0 0"/>
    <axis xyz="2.22044604925e-16 -1.0 0.0"/>
    <parent link="r_wrist_1"/>
    <child link="r_hand"/>
    <limit effort="50000" lower="-0.349065850399" upper="0.436332312999" velocity="50000"/>
    <dynamics damping="1.0" friction="0.0"/>
  </joint>
  <link name="r_hand_dh_frame"/>
  <joint name="r_hand_dh_frame_fixed_joint" type="fixed">
    <origin xyz="-0.0576542978428 -0.0055568 0.0136938323083" rpy="-1.57079632679 -0.261799319827 3.14159265359"/>
    <axis xyz="0.0 0.0 1.0"/>
    <parent link="r_hand"/>
    <child link="r_hand_dh_frame"/>
  </joint>
  <link name="r_hand_thumb_0">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="0.01"/>
      <inertia ixx="0.001" ixy="0.0" ixz="0.0" iyy="0.001" iyz="0.0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 3.14159265359 1.57079632679"/>
      <geometry>
        <mesh filename="package://iCub/meshes/full_RightThumb0.dae" scale="1.0 1.0 1.0"/>
      </geometry>
      <material name="r_hand_thumb_0_color">
        <color rgba="0.9 0.9 0.9 1"/>
      </material>
    </visual>
    <collision>
      <max_contacts>1</max_contacts>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 3.14159265359 1.57079632679"/>
      <geometry>
        <mesh filename="package://iCub/meshes/col_RightThumb0.dae" scale="1.0 1.0 1.0"/>
      </geometry>
    </collision>
  </link>
  <joint name="r_hand_thumb_0_joint" type="revolute">
    <origin xyz="-0.0318492127582281 -0.00405679999993591 0.0192026964178796" rpy="0.0880846384483103 -1.32396952212432 2.97584384270403"/>
    <axis xyz="0.0 0.0 1.0"/>
    <parent link="r_hand"/>
    <child link="r_hand_thumb_0"/>
    <limit effort="50000" lower="0.0" upper="1.5707963267948966" velocity="50000"/>
    <dynamics friction="0.0"/>
  </joint>
  <link name="r_hand_thumb_1">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="0.01"/>
      <inertia ixx="0.001" ixy="0.0" ixz="0.0" iyy="0.001" iyz="0.0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0.0 0.0 0.0" rpy="3.14159265358979 0.0 0.0"/>
      <geometry>
        <mesh filename="package://iCub/meshes/full_RightThumb1.dae" scale="1.0 1.0 1.0"/>
      </geometry>
      <material name="r_hand_thumb_1_color">
        <color rgba="0.9 0.9 0.9 1"/>
      </material>
    </visual>
    <collision>
      <max_contacts>1</max_contacts>
      <origin xyz="0.0 0.0 0.0" rpy="3.14159265358979 0.0 0.0"/>
      <geometry>
        <mesh filename="package://iCub/meshes/col_RightThumb1.dae" scale="1.0 1.0 1.0"/>
      </geometry>
    </collision>
  </link>
  <joint name="r_hand_thumb_1_joint" type="revolute">
    <origin xyz="0.0211 0.0049 -3.00038465791102e-19" rpy="-1.5707963267949 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <parent link="r_hand_thumb_0"/>
    <child link="r_hand_thumb_1"/>
    <limit effort="50000" lower="0.0" upper="1.5707963267948966" velocity="50000"/>
    <dynamics friction="0.0"/>
  </joint>
  <link name="r_hand_thumb_2">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="0.01"/>
      <inertia ixx="0.001" ixy="0.0" ixz="0.0" iyy="0.001" iyz="0.0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0.0 0.0 0.0" rpy="3.14159265358979 0.0 0.0"/>
      <geometry>
        <mesh filename="package://iCub/meshes/full_RightThumb2.dae" scale="1.0 1.0 1.0"/>
      </geometry>
      <material name="r_hand_thumb_2_color">
        <color rgba="0.9 0.9 0.9 1"/>
      </material>
    </visual>
    <collision>
      <max_contacts>1</max_contacts>
      <origin xyz="0.0 0.0 0.0" rpy="3.14159265358979 0.0 0.0"/>
      <geometry>
        <mesh filename="package://iCub/meshes/col_RightThumb2.dae" scale="1.0 1.0 1.0"/>
      </geometry>
    </collision>
  </link>
  <joint name="r_hand_thumb_2_joint" type="revolute">
    <origin xyz="0.026 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <parent link="r_hand_thumb_1"/>
    <child link="r_hand_thumb_2"/>
    <limit effort="50000" lower="0.0" upper="1.5707963267948966" velocity="50000"/>
    <dynamics friction="0.0"/>
  </joint>
  <link name="r_hand_thumb_3">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="0.01"/>
      <inertia ixx="0.001" ixy="0.0" ixz="0.0" iyy="0.001" iyz="0.0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 3.14159265358979"/>
      <geometry>
        <mesh filename="package://iCub/meshes/full_RightThumb3.dae" scale="1.0 1.0 1.0"/>
      </geometry>
      <material name="r_hand_thumb_3_color">
        <color rgba="0.9 0.9 0.9 1"/>
      </material>
    </visual>
    <collision>
      <max_contacts>1</max_contacts>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 3.14159265358979"/>
      <geometry>
        <mesh filename="package://iCub/meshes/col_RightThumb3.dae" scale="1.0 1.0 1.0"/>
      </geometry>
    </collision>
  </link>
  <joint name="r_hand_thumb_3_joint" type="revolute">
    <origin xyz="0.022 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <parent link="r_hand_thumb_2"/>
    <child link="r_hand_thumb_3"/>
    <limit effort="50000" lower="0.0" upper="1.5707963267948966" velocity="50000"/>
    <dynamics friction="0.0"/>
  </joint>
  <link name="r_hand_thumb_tip"/>
  <joint name="r_hand_thumb_tip_joint" type="fixed">
    <origin xyz="0.0168 0.0 0.0" rpy="-1.5707963267948966 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <parent link="r_hand_thumb_3"/>
    <child link="r_hand_thumb_tip"/>
  </joint>
  <link name="r_hand_index_0">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="0.01"/>
      <inertia ixx="0.001" ixy="0.0" ixz="0.0" iyy="0.001" iyz="0.0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0.0 0.0 0.0" rpy="3.14159265358979 0.0 3.14159265358979"/>
      <geometry>
        <mesh filename="package://iCub/meshes/full_RightIndex0.dae" scale="1.0 1.0 1.0"/>
      </geometry>
      <material name="r_hand_index_0_color">
        <color rgba="0.9 0.9 0.9 1"/>
      </material>
    </visual>
    <collision>
      <max_contacts>1</max_contacts>
      <origin xyz="0.0 0.0 0.0" rpy="3.14159265358979 0.0 3.14159265358979"/>
      <geometry>
        <mesh filename="package://iCub/meshes/col_RightIndex0.dae" scale="1.0 1.0 1.0"/>
      </geometry>
    </collision>
  </link>
  <joint name="r_hand_index_0_joint" type="revolute">
    <origin xyz="-0.0525584344285222 0.00514320000012944 0.039473341148855" rpy="1.48159614751736 -2.80851293007006 0.00659385709493776"/>
    <axis xyz="0.0 0.0 1.0"/>
    <parent link="r_hand"/>
    <child link="r_hand_index_0"/>
    <limit effort="50000" lower="-0.3490658503988659" upper="0.0" velocity="50000"/>
    <dynamics friction="0.0"/>
  </joint>
  <link name="r_hand_index_1">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="0.01"/>
      <inertia ixx="0.001" ixy="0.0" ixz="0.0" iyy="0.001" iyz="0.0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0.0 0.0 0.0" rpy="3.14159265358979 0.0 0.0"/>
      <geometry>
        <mesh filename="package://iCub/meshes/full_RightIndex1.dae" scale="1.0 1.0 1.0"/>
      </geometry>
      <material name="r_hand_index_1_color">
        <color rgba="0.9 0.9 0.9 1"/>
      </material>
    </visual>
    <collision>
      <max_contacts>1</max_contacts>
      <origin xyz="0.0 0.0 0.0" rpy="3.14159265358979 0.0 0.0"/>
      <geometry>
        <mesh filename="package://iCub/meshes/col_RightIndex1.dae" scale="1.0 1.0 1.0"/>
      </geometry>
    </collision>
  </link>
  <joint name="r_hand_index_1_joint" type="revolute">
    <origin xyz="0.0148 0.00175 -1.07156594925393e-19" rpy="1.5707963267949 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <parent link="r_hand_index_0"/>
    <child link="r_hand_index_1"/>
    <limit effort="50000" lower="0.0" upper="1.5707963267948966" velocity="50000"/>
    <dynamics friction="0.0"/>
  </joint>
  <link name="r_hand_index_2">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="0.01"/>
      <inertia ixx="0.001" ixy="0.0" ixz="0.0" iyy="0.001" iyz="0.0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0.0 0.0 0.0" rpy="3.14159265358979 0.0 0.0"/>
      <geometry>
        <mesh filename="package://iCub/meshes/full_RightIndex2.dae" scale="1.0 1.0 1.0"/>
      </geometry>
      <material name="r_hand_index_2_color">
        <color rgba="0.9 0.9 0.9 1"/>
      </material>
    </visual>
    <collision>
      <max_contacts>1</max_contacts>
      <origin xyz="0.0 0.0 0.0" rpy="3.14159265358979 0.0 0.0"/>
      <geometry>
        <mesh filename="package://iCub/meshes/col_RightIndex2.dae" scale="1.0 1.0 1.0"/>
      </geometry>
    </collision>
  </link>
  <joint name="r_hand_index_2_joint" type="revolute">
    <origin xyz="0.0259 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <parent link="r_hand_index_1"/>
    <child link="r_hand_index_2"/>
    <limit effort="50000" lower="0.0" upper="1.5707963267948966" velocity="50000"/>
    <dynamics friction="0.0"/>
  </joint>
  <link name="r_hand_index_3">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="0.01"/>
      <inertia ixx="0.001" ixy="0.0" ixz="0.0" iyy="0.001" iyz="0.0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0.0 0.0 0.0" rpy="3.14159265358979 0.0 3.14159265358979"/>
      <geometry>
        <mesh filename="package://iCub/meshes/full_RightIndex3.dae" scale="1.0 1.0 1.0"/>
      </geometry>
      <material name="r_hand_index_3_color">
        <color rgba="0.9 0.9 0.9 1"/>
      </material>
    </visual>
    <collision>
      <max_contacts>1</max_contacts>
      <origin xyz="0.0 0.0 0.0" rpy="3.14159265358979 0.0 3.14159265358979"/>
      <geometry>
        <mesh filename="package://iCub/meshes/col_RightIndex3.dae" scale="1.0 1.0 1.0"/>
      </geometry>
    </collision>
  </link>
  <joint name="r_hand_index_3_joint" type="revolute">
    <origin xyz="0.022 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <parent link="r_hand_index_2"/>
    <child link="r_hand_index_3"/>
    <limit effort="50000" lower="0.0" upper="1.5707963267948966" velocity="50000"/>
    <dynamics friction="0.0"/>
  </joint>
  <link name="r_hand_index_tip"/>
  <joint name="r_hand_index_tip_joint" type="fixed">
    <origin xyz="0.0168 0.0 0.0" rpy="-1.5707963267948966 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <parent link="r_hand_index_3"/>
    <child link="r_hand_index_tip"/>
  </joint>
  <link name="r_hand_middle_0">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0 0 0"/>
      <mass value="0.01"/>
      <inertia ixx="0.001" ixy="0.0" ixz="0.0" iyy="0.001" iyz="0.0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0.0 0.0 0.0035" rpy="0.0 0.0 0.0"/>
      <geometry>
        <mesh filename="package://iCub/meshes/full_RightMiddle0.dae" scale="1.0 1.0 1.0"/>
      </geometry>
      <material name="r_hand_middle_0_color">
        <color rgba="0.9 0.9 0.9 1"/>
      </material>
    </visual>
    <collision>
      <max_contacts>1</max_contacts>
      <origin xyz="0.0 0.0 0.0035" rpy="0.0 0.0 0.0"/>
      <geometry>
        <mesh filename="package://iCub/meshes/col_RightMiddle0.dae" scale="1.0 1.0 1.0"/>
      </geometry>
    </collision>
  </link>
  <joint name="r_hand_middle_0_joint" type="revolute">
    <origin xyz="-0.057540451023329 0.00604320000004786 0.0237779752515841" rpy="1.57079632679979 -2.87979333376279 2.06501482580279e-13"/>
    <axis xyz="0.0 0.0 1.0"/>
    <parent link="r_hand"/>
    <child link="r_hand_middle_0"/>
    <limit effort="50000" lower="0.0" upper="0.0" velocity="50000"/>
    <dynamics friction="0.0"/>
  </joint>
  <link name="r_hand_middle_1">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="0.01"/>
      <inertia ixx="0.001" ixy="0.0" ixz="0.0" iyy="0.001" iyz="0.0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0.0 0.0 0.0" rpy="3.14159265358979 0.0 0.0"/>
      <geometry>
        <mesh filename="package://iCub/meshes/full_RightMiddle1.dae" scale="1.0 1.0 1.0"/>
      </geometry>
      <material name="r_hand_middle_1_color">
        <color rgba="0.9 0.9 0.9 1"/>
      </material>
    </visual>
    <collision>
      <max_contacts>1</max_contacts>
      <origin xyz="0.0 0.0 0.0" rpy="3.14159265358979 0.0 0.0"/>
      <geometry>
        <mesh filename="package://iCub/meshes/col_RightMiddle1.dae" scale="1.0 1.0 1.0"/>
      </geometry>
    </collision>
  </link>
  <joint name="r_hand_middle_1_joint" type="revolute">
    <origin xyz="0.0153 0.0022 -1.34711147906209e-19" rpy="1.5707963267949 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <parent link="r_hand_middle_0"/>
    <child link="r_hand_middle_1"/>
    <limit effort="50000" lower="0.0" upper="1.5707963267948966" velocity="50000"/>
    <dynamics friction="0.0"/>
  </joint>
  <link name="r_hand_middle_2">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="0.01"/>
      <inertia ixx="0.001" ixy="0.0" ixz="0.0" iyy="0.001" iyz="0.0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 3.14159265358979"/>
      <geometry>
        <mesh filename="package://iCub/meshes/full_RightMiddle2.dae" scale="1.0 1.0 1.0"/>
      </geometry>
      <material name="r_hand_middle_2_color">
        <color rgba="0.9 0.9 0.9 1"/>
      </material>
    </visual>
    <collision>
      <max_contacts>1</max_contacts>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 3.14159265358979"/>
      <geometry>
        <mesh filename="package://iCub/meshes/col_RightMiddle2.dae" scale="1.0 1.0 1.0"/>
      </geometry>
    </collision>
  </link>
  <joint name="r_hand_middle_2_joint" type="revolute">
    <origin xyz="0.0258 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <parent link="r_hand_middle_1"/>
    <child link="r_hand_middle_2"/>
    <limit effort="50000" lower="0.0" upper="1.5707963267948966" velocity="50000"/>
    <dynamics friction="0.0"/>
  </joint>
  <link name="r_hand_middle_3">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="0.01"/>
      <inertia ixx="0.001" ixy="0.0" ixz="0.0" iyy="0.001" iyz="0.0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 3.14159265358979"/>
      <geometry>
        <mesh filename="package://iCub/meshes/full_RightMiddle3.dae" scale="1.0 1.0 1.0"/>
      </geometry>
      <material name="r_hand_middle_3_color">
        <color rgba="0.9 0.9 0.9 1"/>
      </material>
    </visual>
    <collision>
      <max_contacts>1</max_contacts>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 3.14159265358979"/>
      <geometry>
        <mesh filename="package://iCub/meshes/col_RightMiddle3.dae" scale="1.0 1.0 1.0"/>
      </geometry>
    </collision>
  </link>
  <joint name="r_hand_middle_3_joint" type="revolute">
    <origin xyz="0.024 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <parent link="r_hand_middle_2"/>
    <child link="r_hand_middle_3"/>
    <limit effort="50000" lower="0.0" upper="1.5707963267948966" velocity="50000"/>
    <dynamics friction="0.0"/>
  </joint>
  <link name="r_hand_middle_tip"/>
  <joint name="r_hand_middle_tip_joint" type="fixed">
    <origin xyz="0.0168 0.0 0.0" rpy="-1.5707963267948966 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <parent link="r_hand_middle_3"/>
    <child link="r_hand_middle_tip"/>
  </joint>
  <link name="r_hand_ring_0">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0 0 0"/>
      <mass value="0.01"/>
      <inertia ixx="0.001" ixy="0.0" ixz="0.0" iyy="0.001" iyz="0.0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0.0 0.0 0.0" rpy="3.14159265358979 0.0 3.14159265358979"/>
      <geometry>
        <mesh filename="package://iCub/meshes/full_RightRing0.dae" scale="1.0 1.0 1.0"/>
      </geometry>
      <material name="r_hand_ring_0_color">
        <color rgba="0.9 0.9 0.9 1"/>
      </material>
    </visual>
    <collision>
      <max_contacts>1</max_contacts>
      <origin xyz="0.0 0.0 0.0" rpy="3.14159265358979 0.0 3.14159265358979"/>
      <geometry>
        <mesh filename="package://iCub/meshes/col_RightRing0.dae" scale="1.0 1.0 1.0"/>
      </geometry>
    </collision>
  </link>
  <joint name="r_hand_ring_0_joint" type="revolute">
    <origin xyz="-0.0606910842022157 0.00544319999997171 0.00865822622681494" rpy="-1.54796540941373 -0.154343069643928 3.05377499029501"/>
    <axis xyz="0.0 0.0 1.0"/>
    <parent link="r_hand"/>
    <child link="r_hand_ring_0"/>
    <limit effort="50000" lower="0.0" upper="0.3490658503988659" velocity="50000"/>
    <dynamics friction="0.0"/>
  </joint>
  <link name="r_hand_ring_1">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="0.01"/>
      <inertia ixx="0.001" ixy="0.0" ixz="0.0" iyy="0.001" iyz="0.0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <geometry>
        <mesh filename="package://iCub/meshes/full_RightRing1.dae" scale="1.0 1.0 1.0"/>
      </geometry>
      <material name="r_hand_ring_1_color">
        <color rgba="0.9 0.9 0.9 1"/>
      </material>
    </visual>
    <collision>
      <max_contacts>1</max_contacts>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <geometry>
        <mesh filename="package://iCub/meshes/col_RightRing1.dae" scale="1.0 1.0 1.0"/>
      </geometry>
    </collision>
  </link>
  <joint name="r_hand_ring_1_joint" type="revolute">
    <origin xyz="0.0148 0.00175 -1.07156594925393e-19" rpy="1.5707963267949 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <parent link="r_hand_ring_0"/>
    <child link="r_hand_ring_1"/>
    <limit effort="50000" lower="0.0" upper="1.5707963267948966" velocity="50000"/>
    <dynamics friction="0.0"/>
  </joint>
  <link name="r_hand_ring_2">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="0.01"/>
      <inertia ixx="0.001" ixy="0.0" ixz="0.0" iyy="0.001" iyz="0.0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0.0 0.0 0.0" rpy="3.14159265358979 0.0 0.0"/>
      <geometry>
        <mesh filename="package://iCub/meshes/full_RightRing2.dae" scale="1.0 1.0 1.0"/>
      </geometry>
      <material name="r_hand_ring_2_color">
        <color rgba="0.9 0.9 0.9 1"/>
      </material>
    </visual>
    <collision>
      <max_contacts>1</max_contacts>
      <origin xyz="0.0 0.0 0.0" rpy="3.14159265358979 0.0 0.0"/>
      <geometry>
        <mesh filename="package://iCub/meshes/col_RightRing2.dae" scale="1.0 1.0 1.0"/>
      </geometry>
    </collision>
  </link>
  <joint name="r_hand_ring_2_joint" type="revolute">
    <origin xyz="0.0259 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <parent link="r_hand_ring_1"/>
    <child link="r_hand_ring_2"/>
    <limit effort="50000" lower="0.0" upper="1.5707963267948966" velocity="50000"/>
    <dynamics friction="0.0"/>
  </joint>
  <link name="r_hand_ring_3">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="0.01"/>
      <inertia ixx="0.001" ixy="0.0" ixz="0.0" iyy="0.001" iyz="0.0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0.0 0.0 0.0" rpy="3.14159265358979 0.0 3.14159265358979"/>
      <geometry>
        <mesh filename="package://iCub/meshes/full_RightRing3.dae" scale="1.0 1.0 1.0"/>
      </geometry>
      <material name="r_hand_ring_3_color">
        <color rgba="0.9 0.9 0.9 1"/>
      </material>
    </visual>
    <collision>
      <max_contacts>1</max_contacts>
      <origin xyz="0.0 0.0 0.0" rpy="3.14159265358979 0.0 3.14159265358979"/>
      <geometry>
        <mesh filename="package://iCub/meshes/col_RightRing3.dae" scale="1.0 1.0 1.0"/>
      </geometry>
    </collision>
  </link>
  <joint name="r_hand_ring_3_joint" type="revolute">
    <origin xyz="0.022 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <parent link="r_hand_ring_2"/>
    <child link="r_hand_ring_3"/>
    <limit effort="50000" lower="0.0" upper="1.5707963267948966" velocity="50000"/>
    <dynamics friction="0.0"/>
  </joint>
  <link name="r_hand_ring_tip"/>
  <joint name="r_hand_ring_tip_joint" type="fixed">
    <origin xyz="0.0168 0.0 0.0" rpy="-1.5707963267948966 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <parent link="r_hand_ring_3"/>
    <child link="r_hand_ring_tip"/>
  </joint>
  <link name="r_hand_little_0">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0 0 0"/>
      <mass value="0.01"/>
      <inertia ixx="0.001" ixy="0.0" ixz="0.0" iyy="0.001" iyz="0.0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0.0 0.0 0.0038" rpy="0.0 0.0 0.0"/>
      <geometry>
        <mesh filename="package://iCub/meshes/full_RightLittle0.dae" scale="1.0 1.0 1.0"/>
      </geometry>
      <material name="r_hand_little_0_color">
        <color rgba="0.9 0.9 0.9 1"/>
      </material>
    </visual>
    <collision>
      <max_contacts>1</max_contacts>
      <origin xyz="0.0 0.0 0.0038" rpy="0.0 0.0 0.0"/>
      <geometry>
        <mesh filename="package://iCub/meshes/col_RightLittle0.dae" scale="1.0 1.0 1.0"/>
      </geometry>
    </collision>
  </link>
  <joint name="r_hand_little_0_joint" type="revolute">
    <origin xyz="-0.0636290045193172 0.00444319999987861 -0.0101109273025847" rpy="-1.54796540941373 -0.154343069643928 3.05377499029501"/>
    <axis xyz="0.0 0.0 1.0"/>
    <parent link="r_hand"/>
    <child link="r_hand_little_0"/>
    <limit effort="50000" lower="0.0" upper="0.3490658503988659" velocity="50000"/>
    <dynamics friction="0.0"/>
  </joint>
  <link name="r_hand_little_1">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="0.01"/>
      <inertia ixx="0.001" ixy="0.0" ixz="0.0" iyy="0.001" iyz="0.0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0.0 0.0 0.0" rpy="3.14159265358979 0.0 0.0"/>
      <geometry>
        <mesh filename="package://iCub/meshes/full_RightLittle1.dae" scale="1.0 1.0 1.0"/>
      </geometry>
      <material name="r_hand_little_1_color">
        <color rgba="0.9 0.9 0.9 1"/>
      </material>
    </visual>
    <collision>
      <max_contacts>1</max_contacts>
      <origin xyz="0.0 0.0 0.0" rpy="3.14159265358979 0.0 0.0"/>
      <geometry>
        <mesh filename="package://iCub/meshes/col_RightLittle1.dae" scale="1.0 1.0 1.0"/>
      </geometry>
    </collision>
  </link>
  <joint name="r_hand_little_1_joint" type="revolute">
    <origin xyz=" 0.0148 -0.00175 1.07156594925393e-19" rpy="1.5707963267949 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <parent link="r_hand_little_0"/>
    <child link="r_hand_little_1"/>
    <limit effort="50000" lower="0.0" upper="1.5707963267948966" velocity="50000"/>
    <dynamics friction="0.0"/>
  </joint>
  <link name="r_hand_little_2">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="0.01"/>
      <inertia ixx="0.001" ixy="0.0" ixz="0.0" iyy="0.001" iyz="0.0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0.0 0.0 0.0" rpy="3.14159265358979 0.0 0.0"/>
      <geometry>
        <mesh filename="package://iCub/meshes/full_RightLittle2.dae" scale="1.0 1.0 1.0"/>
      </geometry>
      <material name="r_hand_little_2_color">
        <color rgba="0.9 0.9 0.9 1"/>
      </material>
    </visual>
    <collision>
      <max_contacts>1</max_contacts>
      <origin xyz="0.0 0.0 0.0" rpy="3.14159265358979 0.0 0.0"/>
      <geometry>
        <mesh filename="package://iCub/meshes/col_RightLittle2.dae" scale="1.0 1.0 1.0"/>
      </geometry>
    </collision>
  </link>
  <joint name="r_hand_little_2_joint" type="revolute">
    <origin xyz="0.0219 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <parent link="r_hand_little_1"/>
    <child link="r_hand_little_2"/>
    <limit effort="50000" lower="0.0" upper="1.5707963267948966" velocity="50000"/>
    <dynamics friction="0.0"/>
  </joint>
  <link name="r_hand_little_3">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="0.01"/>
      <inertia ixx="0.001" ixy="0.0" ixz="0.0" iyy="0.001" iyz="0.0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0.0 0.0 0.0" rpy="3.14159265358979 0.0 3.14159265358979"/>
      <geometry>
        <mesh filename="package://iCub/meshes/full_RightLittle3.dae" scale="1.0 1.0 1.0"/>
      </geometry>
      <material name="r_hand_little_3_color">
        <color rgba="0.9 0.9 0.9 1"/>
      </material>
    </visual>
    <collision>
      <max_contacts>1</max_contacts>
      <origin xyz="0.0 0.0 0.0" rpy="3.14159265358979 0.0 3.14159265358979"/>
      <geometry>
        <mesh filename="package://iCub/meshes/col_RightLittle3.dae" scale="1.0 1.0 1.0"/>
      </geometry>
    </collision>
  </link>
  <joint name="r_hand_little_3_joint" type="revolute">
    <origin xyz="0.019 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <parent link="r_hand_little_2"/>
    <child link="r_hand_little_3"/>
    <limit effort="50000" lower="0.0" upper="1.5707963267948966" velocity="50000"/>
    <dynamics friction="0.0"/>
  </joint>
  <link name="r_hand_little_tip"/>
  <joint name="r_hand_little_tip_joint" type="fixed">
    <origin xyz="0.0168 0.0 0.0" rpy="-1.5707963267948966 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <parent link="r_hand_little_3"/>
    <child link="r_hand_little_tip"/>
  </joint>
  <link name="l_shoulder_1">
    <inertial>
      <origin xyz="-0.008985 -3.3e-05 -0.0088998" rpy="0 0 0"/>
      <mass value="0.114882"/>
      <inertia ixx="0.01" ixy="-1.77064e-08" ixz="3.55951e-06" iyy="0.01" iyz="6.57597e-08" izz="0.01"/>
    </inertial>
    <visual>
      <origin xyz="-0.120257482 0 -0.032223" rpy="0 0 0"/>
      <geometry>
        <mesh filename="package://iCub/meshes/simmechanics/sim_sea_2-5_l_shoulder_1_prt-binary.stl" scale="0.001 0.001 0.001"/>
      </geometry>
      <material name="l_shoulder_1_color">
        <color rgba="0.9 0.9 0.9 1"/>
      </material>
    </visual>
    <collision>
      <origin xyz="-0.120257482 0 -0.032223" rpy="0 0 0"/>
      <geometry>
        <mesh filename="package://iCub/meshes/simmechanics/sim_sea_2-5_l_shoulder_1_prt-binary.stl" scale="0.001 0.001 0.001"/>
      </geometry>
    </collision>
  </link>
  <joint name="l_shoulder_pitch" type="revolute">
    <origin xyz="0.120016000191 0.0928 0.0079693" rpy="0 0 0"/>
    <axis xyz="0.965926 0.0 0.258819"/>
    <parent link="chest"/>
    <child link="l_shoulder_1"/>
    <limit effort="50000" lower="-1.66678943565" upper="0.174532925199" velocity="50000"/>
    <dynamics damping="1.0" friction="0.0"/>
  </joint>
  <link name="l_shoulder_2">
    <inertial>
      <origin xyz="0.0214745951272 0.000268957899687 -0.0194107361535" rpy="0 0 0"/>
      <mass value="0.238162"/>
      <inertia ixx="0.01" ixy="1.19701e-07" ixz="-1.29687e-05" iyy="0.01" iyz="1.20112e-06" izz="0.01"/>
    </inertial>
    <visual>
      <origin xyz="-0.106586691581 1.10800934344e-07 -0.040743380771" rpy="0 0 0"/>
      <geometry>
        <mesh filename="package://iCub/meshes/simmechanics/sim_sea_2-5_l_shoulder_2_prt-binary.stl" scale="0.001 0.001 0.001"/>
      </geometry>
      <material name="l_shoulder_2_color">
        <color rgba="0.9 0.9 0.9 1"/>
      </material>
    </visual>
    <collision>
      <origin xyz="-0.106586691581 1.10800934344e-07 -0.040743380771" rpy="0 0 0"/>
      <geometry>
        <mesh filename="package://iCub/meshes/simmechanics/sim_sea_2-5_l_shoulder_2_prt-binary.stl" scale="0.001 0.001 0.001"/>
      </geometry>
    </collision>
  </link>
  <joint name="l_shoulder_roll" type="revolute">
    <origin xyz="-0.013671 0 0.0085204" rpy="0.270597317916 0.252680177542 -1.50155688559"/>
    <axis xyz="-0.258819 2.77555756156e-17 0.965926"/>
    <parent link="l_shoulder_1"/>
    <child link="l_shoulder_2"/>
    <limit effort="50000" lower="0.0" upper="2.80648943721" velocity="50000"/>
    <dynamics damping="1.0" friction="0.0"/>
  </joint>
  <link name="l_shoulder_3">
    <inertial>
      <origin xyz="0.026798412222 -1.6e-05 0.0146956806177" rpy="0 0 0"/>
      <mass value="0.35913"/>
      <inertia ixx="0.01" ixy="-2.22441e-07" ixz="-4.95846e-05" iyy="0.01" iyz="1.07538e-07" izz="0.01"/>
    </inertial>
    <visual>
      <origin xyz="-0.131901037685 0 -0.0353427669194" rpy="0 0 0"/>
      <geometry>
        <mesh filename="package://iCub/meshes/simmechanics/sim_sea_2-5_l_upper_arm_prt-binary.stl" scale="0.001 0.001 0.001"/>
      </geometry>
      <material name="l_shoulder_3_color">
        <color rgba="0.9 0.9 0.9 1"/>
      </material>
    </visual>
    <collision>
      <origin xyz="-0.131901037685 0 -0.0353427669194" rpy="0 0 0"/>
      <geometry>
        <mesh filename="package://iCub/meshes/simmechanics/sim_sea_2-5_l_upper_arm_prt-binary.stl" scale="0.001 0.001 0.001"/>
      </geometry>
    </collision>
  </link>
  <joint name="l_shoulder_yaw" type="revolute">
    <origin xyz="0.0253143468312 1.11636438205e-07 -0.00540061656265" rpy="-0.252689546175 -0.0085186183214 -0.067039889142"/>
    <axis xyz="0.965925843882 2.22044604925e-16 0.258818979447"/>
    <parent link="l_shoulder_2"/>
    <child link="l_shoulder_3"/>
    <limit effort="50000" lower="-0.645771823238" upper="1.3962634016" velocity="50000"/>
    <dynamics damping="1.0" friction="0.0"/>
  </joint>
  <link name="l_upper_arm">
    <inertial>
      <origin xyz="-0.006121 -0.000189 0.0293684" rpy="0 -1.30899700697 -3.14159265359"/>
      <mass value="0.746799"/>
      <inertia ixx="0.000509731" ixy="-6.90767e-07" ixz="1.20048e-05" iyy="0.00067086" iyz="3.11833e-06" izz="0.000601202"/>
    </inertial>
    <visual>
      <origin xyz="-0.015 0 -0.1933" rpy="0 -1.30899700697 -3.14159265359"/>
      <geometry>
        <mesh filename="package://iCub/meshes/simmechanics/sim_sea_2-5_l_elbow_prt-binary.stl" scale="0.001 0.001 0.001"/>
      </geometry>
      <material name="l_upper_arm_color">
        <color rgba="0.635 0.137 0.114 1"/>
      </material>
    </visual>
    <collision>
      <origin xyz="-0.015 0 -0.1933" rpy="0 -1.30899700697 -3.14159265359"/>
      <geometry>
        <mesh filename="package://iCub/meshes/simmechanics/sim_sea_2-5_l_elbow_prt-binary.stl" scale="0.001 0.001 0.001"/>
      </geometry>
    </collision>
  </link>
  <joint name="l_arm_ft_sensor" type="fixed">
    <origin xyz="0.0509301432452 0 0.0291758294659" rpy="0 -1.30899700697 3.14159265359"/>
    <parent link="l_shoulder_3"/>
    <child link="l_upper_arm"/>
    <dynamics damping="0.1"/>
  </joint>
  <link name="l_elbow_1">
    <inertial>
      <origin xyz="0.00673912932843 0.0303019 -0.00465769236154" rpy="0 0 0"/>
      <mass value="0.267903"/>
      <inertia ixx="0.01" ixy="-7.37159e-06" ixz="1.04505e-05" iyy="0.01" iyz="3.9319e-06" izz="0.01"/>
    </inertial>
    <visual>
      <origin xyz="-0.259390463317 0.0339999 -0.0850325886962" rpy="0 0 0"/>
      <geometry>
        <mesh filename="package://iCub/meshes/simmechanics/sim_sea_2-5_l_elbow_prosup_prt-binary.stl" scale="0.001 0.001 0.001"/>
      </geometry>
      <material name="l_elbow_1_color">
        <color rgba="0.9 0.9 0.9 1"/>
      </material>
    </visual>
    <collision>
      <origin xyz="-0.259390463317 0.0339999 -0.0850325886962" rpy="0 0 0"/>
      <geometry>
        <mesh filename="package://iCub/meshes/simmechanics/sim_sea_2-5_l_elbow_prosup_prt-binary.stl" scale="0.001 0.001 0.001"/>
      </geometry>
    </collision>
  </link>
  <joint name="l_elbow" type="revolute">
    <origin xyz="0 0.0339999 0.07926" rpy="0 -1.30899700697 -3.14159265359"/>
    <axis xyz="2.22044604925e-16 -1.0 0.0"/>
    <parent link="l_upper_arm"/>
    <child link="l_elbow_1"/>
    <limit effort="50000" lower="0.261799387799" upper="1.85004900711" velocity="50000"/>
    <dynamics damping="1.0" friction="0.0"/>
  </joint>
  <link name="l_forearm">
    <inertial>
      <origin xyz="0.0404511828823 -0.000686 0.00532363214379" rpy="0 0 0"/>
      <mass value="0.636185"/>
      <inertia ixx="0.000371447" ixy="4.34562e-06" ixz="-0.000105871" iyy="0.000674229" iyz="4.05222e-06" izz="0.000557115"/>
    </inertial>
    <visual>
      <origin xyz="-0.296886967375 0 -0.0795506015227" rpy="0 0 0"/>
      <geometry>
        <mesh filename="package://iCub/meshes/simmechanics/sim_sea_2-5_l_forearm_prt-binary.stl" scale="0.001 0.001 0.001"/>
      </geometry>
      <material name="l_forearm_color">
        <color rgba="0.635 0.137 0.114 1"/>
      </material>
    </visual>
    <collision>
      <origin xyz="-0.296886967375 0 -0.0795506015227" rpy="0 0 0"/>
      <geometry>
        <mesh filename="package://iCub/meshes/simmechanics/sim_sea_2-5_l_forearm_prt-binary.stl" scale="0.001 0.001 0.001"/>
      </geometry>
    </collision>
  </link>
  <joint name="l_wrist_prosup" type="revolute">
    <origin xyz="0.0384624299027 0.0339999 -0.00522316819403" rpy="0 0 0"/>
    <axis xyz="0.965925843882 2.22044604925e-16 0.258818979447"/>
    <parent link="l_elbow_1"/>
    <child link="l_forearm"/>
    <limit effort="50000" lower="-1.0471975512" upper="1.0471975512" velocity="50000"/>
    <dynamics damping="1.0" friction="0.0"/>
  </joint>
  <link name="l_forearm_dh_frame"/>
  <joint name="l_forearm_dh_frame_fixed_joint" type="fixed">
    <origin xyz="0.102871102373 7.00000000002e-06 0.0275642213111" rpy="2.87979333376 0 1.57079632679"/>
    <parent link="l_forearm"/>
    <child link="l_forearm_dh_frame"/>
    <dynamics damping="0.1"/>
  </joint>
  <link name="l_wrist_1">
    <inertial>
      <origin xyz="-0.000981313804428 -0.001178 0.00408345773913" rpy="0 0 0"/>
      <mass value="0.0362152"/>
      <inertia ixx="0.01" ixy="3.08362e-08" ixz="9.42153e-07" iyy="0.01" iyz="-1.58924e-07" izz="0.01"/>
    </inertial>
    <visual>
      <origin xyz="-0.400314530555 -7.00000000009e-06 -0.105038082269" rpy="0 0 0"/>
      <geometry>
        <mesh filename="package://iCub/meshes/simmechanics/sim_sea_2-5_l_wrist_pitch_prt-binary.stl" scale="0.001 0.001 0.001"/>
      </geometry>
      <material name="l_wrist_1_color">
        <color rgba="0.9 0.9 0.9 1"/>
      </material>
    </visual>
    <collision>
      <origin xyz="-0.400314530555 -7.00000000009e-06 -0.105038082269" rpy="0 0 0"/>
      <geometry>
        <mesh filename="package://iCub/meshes/simmechanics/sim_sea_2-5_l_wrist_pitch_prt-binary.stl" scale="0.001 0.001 0.001"/>
      </geometry>
    </collision>
  </link>
  <joint name="l_wrist_pitch" type="revolute">
    <origin xyz="0.103427563179 7.00000000002e-06 0.0254874807467" rpy="0 0 0"/>
    <axis xyz="0.258818979447 0.0 -0.965925843882"/>
    <parent link="l_forearm"/>
    <child link="l_wrist_1"/>
    <limit effort="50000" lower="-1.3962634016" upper="0.436332312999" velocity="50000"/>
    <dynamics damping="1.0" friction="0.0"/>
  </joint>
  <link name="l_hand">
    <inertial>
      <origin xyz="0.0647680204057 0.0056304 0.0226602208449" rpy="0 0 0"/>
      <mass value="0.247806"/>
      <inertia ixx="0.01" ixy="2.96453e-06" ixz="-3.68906e-05" iyy="0.01" iyz="2.06885e-05" izz="0.01"/>
    </inertial>
    <visual>
      <origin xyz="-0.00271606739980213 -0.0015568 -0.00248235390708518" rpy="1.57079632679979 -0.261799319827 3.32244804390038e-17"/>
      <geometry>
        <mesh filename="package://iCub/meshes/full_LeftHandPalm.dae" scale="1.0 1.0 1.0"/>
      </geometry>
      <material name="l_hand_palm_color">
        <color rgba="0.1 0.1 0.1 1"/>
      </material>
    </visual>
    <visual>
      <origin xyz="0.0576542978428 -0.0055568 0.0136938323083" rpy="-1.57079632679 -0.261799319827 5.74693715701688e-17"/>
      <geometry>
        <mesh filename="package://iCub/meshes/full_LeftTopCover.dae" scale="1.0 1.0 1.0"/>
      </geometry>
      <material name="l_hand_top_color">
        <color rgba="0.1 0.1 0.1 1"/>
      </material>
    </visual>
    <collision>
      <origin xyz="-0.00271606739980213 -0.0015568 -0.00248235390708518" rpy="1.57079632679979 -0.261799319827 3.32244804390038e-17"/>
      <geometry>
        <mesh filename="package://iCub/meshes/col_LeftHandPalm.dae" scale="1.0 1.0 1.0"/>
      </geometry>
    </collision>
  </link>
  <joint name="l_wrist_yaw" type="revolute">
    <origin xyz="-0.000634106499644 -0.0194999 0.00236651831751" rpy="0 0 0"/>
    <axis xyz="-2.22044604925e-16 1.0 0.0"/>
    <parent link="l_wrist_1"/>
    <child link="l_hand"/>
    <limit effort="50000" lower="-0.349065850399" upper="0.436332312999" velocity="50000"/>
    <dynamics damping="1.0" friction="0.0"/>
  </joint>
  <link name="l_hand_dh_frame"/>
  <joint name="l_hand_dh_frame_fixed_joint" type="fixed">
    <origin xyz="0.0576542978428 -0.0055568 0.0136938323083" rpy="-1.57079632679 -0.261799319827 0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <parent link="l_hand"/>
    <child link="l_hand_dh_frame"/>
  </joint>
  <link name="l_hand_thumb_0">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="0.01"/>
      <inertia ixx="0.001" ixy="0.0" ixz="0.0" iyy="0.001" iyz="0.0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0.0 0.0 0.0" rpy="3.14159265358979 0.0 0.0"/>
      <geometry>
        <mesh filename="package://iCub/meshes/full_LeftThumb0.dae" scale="1.0 1.0 1.0"/>
      </geometry>
      <material name="r_hand_thumb_0_color">
        <color rgba="0.9 0.9 0.9 1"/>
      </material>
    </visual>
    <collision>
      <max_contacts>1</max_contacts>
      <origin xyz="0.0 0.0 0.0" rpy="3.14159265358979 0.0 0.0"/>
      <geometry>
        <mesh filename="package://iCub/meshes/col_LeftThumb0.dae" scale="1.0 1.0 1.0"/>
      </geometry>
    </collision>
  </link>
  <joint name="l_hand_thumb_0_joint" type="revolute">
    <origin xyz="0.031849212758224 -0.00405680000005876 0.0192026964178938" rpy="3.05350801517967 -1.32396952212588 0.16574881085148"/>
    <axis xyz="0.0 0.0 1.0"/>
    <parent link="l_hand"/>
    <child link="l_hand_thumb_0"/>
    <limit effort="50000" lower="0.0" upper="1.5707963267948966" velocity="50000"/>
    <dynamics friction="0.0"/>
  </joint>
  <link name="l_hand_thumb_1">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="0.01"/>
      <inertia ixx="0.001" ixy="0.0" ixz="0.0" iyy="0.001" iyz="0.0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0.0 0.0 0.0" rpy="3.14159265358979 0.0 3.14159265358979"/>
      <geometry>
        <mesh filename="package://iCub/meshes/full_LeftThumb1.dae" scale="1.0 1.0 1.0"/>
      </geometry>
      <material name="r_hand_thumb_1_color">
        <color rgba="0.9 0.9 0.9 1"/>
      </material>
    </visual>
    <collision>
      <max_contacts>1</max_contacts>
      <origin xyz="0.0 0.0 0.0" rpy="3.14159265358979 0.0 3.14159265358979"/>
      <geometry>
        <mesh filename="package://iCub/meshes/col_LeftThumb1.dae" scale="1.0 1.0 1.0"/>
      </geometry>
    </collision>
  </link>
  <joint name="l_hand_thumb_1_joint" type="revolute">
    <origin xyz="0.0211 0.0049 -3.00038465791102e-19" rpy="1.5707963267949 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <parent link="l_hand_thumb_0"/>
    <child link="l_hand_thumb_1"/>
    <limit effort="50000" lower="0.0" upper="1.5707963267948966" velocity="50000"/>
    <dynamics friction="0.0"/>
  </joint>
  <link name="l_hand_thumb_2">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="0.01"/>
      <inertia ixx="0.001" ixy="0.0" ixz="0.0" iyy="0.001" iyz="0.0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 3.14159265358979"/>
      <geometry>
        <mesh filename="package://iCub/meshes/full_LeftThumb2.dae" scale="1.0 1.0 1.0"/>
      </geometry>
      <material name="r_hand_thumb_2_color">
        <color rgba="0.9 0.9 0.9 1"/>
      </material>
    </visual>
    <collision>
      <max_contacts>1</max_contacts>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 3.14159265358979"/>
      <geometry>
        <mesh filename="package://iCub/meshes/col_LeftThumb2.dae" scale="1.0 1.0 1.0"/>
      </geometry>
    </collision>
  </link>
  <joint name="l_hand_thumb_2_joint" type="revolute">
    <origin xyz="0.026 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <parent link="l_hand_thumb_1"/>
    <child link="l_hand_thumb_2"/>
    <limit effort="50000" lower="0.0" upper="1.5707963267948966" velocity="50000"/>
    <dynamics friction="0.0"/>
  </joint>
  <link name="l_hand_thumb_3">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="0.01"/>
      <inertia ixx="0.001" ixy="0.0" ixz="0.0" iyy="0.001" iyz="0.0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 3.14159265358979 0.0"/>
      <geometry>
        <mesh filename="package://iCub/meshes/full_LeftThumb3.dae" scale="1.0 1.0 1.0"/>
      </geometry>
      <material name="r_hand_thumb_3_color">
        <color rgba="0.9 0.9 0.9 1"/>
      </material>
    </visual>
    <collision>
      <max_contacts>1</max_contacts>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 3.14159265358979 0.0"/>
      <geometry>
        <mesh filename="package://iCub/meshes/col_LeftThumb3.dae" scale="1.0 1.0 1.0"/>
      </geometry>
    </collision>
  </link>
  <joint name="l_hand_thumb_3_joint" type="revolute">
    <origin xyz="0.022 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <parent link="l_hand_thumb_2"/>
    <child link="l_hand_thumb_3"/>
    <limit effort="50000" lower="0.0" upper="1.5707963267948966" velocity="50000"/>
    <dynamics friction="0.0"/>
  </joint>
  <link name="l_hand_thumb_tip"/>
  <joint name="l_hand_thumb_tip_joint" type="fixed">
    <origin xyz="0.0168 0.0 0.0" rpy="-1.5707963267948966 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <parent link="l_hand_thumb_3"/>
    <child link="l_hand_thumb_tip"/>
  </joint>
  <link name="l_hand_index_0">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="0.01"/>
      <inertia ixx="0.001" ixy="0.0" ixz="0.0" iyy="0.001" iyz="0.0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <geometry>
        <mesh filename="package://iCub/meshes/full_LeftIndex0.dae" scale="1.0 1.0 1.0"/>
      </geometry>
      <material name="r_hand_index_0_color">
        <color rgba="0.9 0.9 0.9 1"/>
      </material>
    </visual>
    <collision>
      <max_contacts>1</max_contacts>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <geometry>
        <mesh filename="package://iCub/meshes/col_LeftIndex0.dae" scale="1.0 1.0 1.0"/>
      </geometry>
    </collision>
  </link>
  <joint name="l_hand_index_0_joint" type="revolute">
    <origin xyz="0.0525584344284928 0.00514319999987161 0.0394733411489562" rpy="-1.48159614750735 -2.80851293007012 3.13499879649432"/>
    <axis xyz="0.0 0.0 -1.0"/>
    <parent link="l_hand"/>
    <child link="l_hand_index_0"/>
    <limit effort="50000" lower="-0.3490658503988659" upper="0.0" velocity="50000"/>
    <dynamics friction="0.0"/>
  </joint>
  <link name="l_hand_index_1">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="0.01"/>
      <inertia ixx="0.001" ixy="0.0" ixz="0.0" iyy="0.001" iyz="0.0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 3.14159265358979"/>
      <geometry>
        <mesh filename="package://iCub/meshes/full_LeftIndex1.dae" scale="1.0 1.0 1.0"/>
      </geometry>
      <material name="r_hand_index_1_color">
        <color rgba="0.9 0.9 0.9 1"/>
      </material>
    </visual>
    <collision>
      <max_contacts>1</max_contacts>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 3.14159265358979"/>
      <geometry>
        <mesh filename="package://iCub/meshes/col_LeftIndex1.dae" scale="1.0 1.0 1.0"/>
      </geometry>
    </collision>
  </link>
  <joint name="l_hand_index_1_joint" type="revolute">
    <origin xyz="0.0148 -0.00175 1.07156594925393e-19" rpy="1.5707963267949 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <parent link="l_hand_index_0"/>
    <child link="l_hand_index_1"/>
    <limit effort="50000" lower="0.0" upper="1.5707963267948966" velocity="50000"/>
    <dynamics friction="0.0"/>
  </joint>
  <link name="l_hand_index_2">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="0.01"/>
      <inertia ixx="0.001" ixy="0.0" ixz="0.0" iyy="0.001" iyz="0.0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 3.14159265358979"/>
      <geometry>
        <mesh filename="package://iCub/meshes/full_LeftIndex2.dae" scale="1.0 1.0 1.0"/>
      </geometry>
      <material name="r_hand_index_2_color">
        <color rgba="0.9 0.9 0.9 1"/>
      </material>
    </visual>
    <collision>
      <max_contacts>1</max_contacts>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 3.14159265358979"/>
      <geometry>
        <mesh filename="package://iCub/meshes/col_LeftIndex2.dae" scale="1.0 1.0 1.0"/>
      </geometry>
    </collision>
  </link>
  <joint name="l_hand_index_2_joint" type="revolute">
    <origin xyz="0.0259 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <parent link="l_hand_index_1"/>
    <child link="l_hand_index_2"/>
    <limit effort="50000" lower="0.0" upper="1.5707963267948966" velocity="50000"/>
    <dynamics friction="0.0"/>
  </joint>
  <link name="l_hand_index_3">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="0.01"/>
      <inertia ixx="0.001" ixy="0.0" ixz="0.0" iyy="0.001" iyz="0.0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0.0 0.0 0.0" rpy="3.14159265358979 0.0 3.14159265358979"/>
      <geometry>
        <mesh filename="package://iCub/meshes/full_LeftIndex3.dae" scale="1.0 1.0 1.0"/>
      </geometry>
      <material name="r_hand_index_3_color">
        <color rgba="0.9 0.9 0.9 1"/>
      </material>
    </visual>
    <collision>
      <max_contacts>1</max_contacts>
      <origin xyz="0.0 0.0 0.0" rpy="3.14159265358979 0.0 3.14159265358979"/>
      <geometry>
        <mesh filename="package://iCub/meshes/col_LeftIndex3.dae" scale="1.0 1.0 1.0"/>
      </geometry>
    </collision>
  </link>
  <joint name="l_hand_index_3_joint" type="revolute">
    <origin xyz="0.022 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <parent link="l_hand_index_2"/>
    <child link="l_hand_index_3"/>
    <limit effort="50000" lower="0.0" upper="1.5707963267948966" velocity="50000"/>
    <dynamics friction="0.0"/>
  </joint>
  <link name="l_hand_index_tip"/>
  <joint name="l_hand_index_tip_joint" type="fixed">
    <origin xyz="0.0168 0.0 0.0" rpy="-1.5707963267948966 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <parent link="l_hand_index_3"/>
    <child link="l_hand_index_tip"/>
  </joint>
  <link name="l_hand_middle_0">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="0.01"/>
      <inertia ixx="0.001" ixy="0.0" ixz="0.0" iyy="0.001" iyz="0.0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0.0 0.0 0.0" rpy="3.14159265358979 0.0 1.5707963267949"/>
      <geometry>
        <mesh filename="package://iCub/meshes/full_LeftMiddle0.dae" scale="1.0 1.0 1.0"/>
      </geometry>
      <material name="r_hand_middle_0_color">
        <color rgba="0.9 0.9 0.9 1"/>
      </material>
    </visual>
    <collision>
      <origin xyz="0.0 0.0 0.0" rpy="3.14159265358979 0.0 1.5707963267949"/>
      <geometry>
        <mesh filename="package://iCub/meshes/col_LeftMiddle0.dae" scale="1.0 1.0 1.0"/>
      </geometry>
    </collision>
  </link>
  <joint name="l_hand_middle_0_joint" type="revolute">
    <origin xyz="0.0575404510232972 0.00604319999995216 0.0237779752516938" rpy="1.57079632679979 -0.261799319827 3.43740493372924e-17"/>
    <axis xyz="0.0 0.0 1.0"/>
    <parent link="l_hand"/>
    <child link="l_hand_middle_0"/>
    <limit effort="50000" lower="0.0" upper="0.3490658503988659" velocity="50000"/>
    <dynamics friction="0.0"/>
  </joint>
  <link name="l_hand_middle_1">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="0.01"/>
      <inertia ixx="0.001" ixy="0.0" ixz="0.0" iyy="0.001" iyz="0.0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 3.14159265358979"/>
      <geometry>
        <mesh filename="package://iCub/meshes/full_LeftMiddle1.dae" scale="1.0 1.0 1.0"/>
      </geometry>
      <material name="r_hand_middle_1_color">
        <color rgba="0.9 0.9 0.9 1"/>
      </material>
    </visual>
    <collision>
      <max_contacts>1</max_contacts>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 3.14159265358979"/>
      <geometry>
        <mesh filename="package://iCub/meshes/col_LeftMiddle1.dae" scale="1.0 1.0 1.0"/>
      </geometry>
    </collision>
  </link>
  <joint name="l_hand_middle_1_joint" type="revolute">
    <origin xyz="0.0153 -0.0022 1.34711147906209e-19" rpy="1.5707963267949 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <parent link="l_hand_middle_0"/>
    <child link="l_hand_middle_1"/>
    <limit effort="50000" lower="0.0" upper="1.5707963267948966" velocity="50000"/>
    <dynamics friction="0.0"/>
  </joint>
  <link name="l_hand_middle_2">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="0.01"/>
      <inertia ixx="0.001" ixy="0.0" ixz="0.0" iyy="0.001" iyz="0.0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 3.14159265358979"/>
      <geometry>
        <mesh filename="package://iCub/meshes/full_LeftMiddle2.dae" scale="1.0 1.0 1.0"/>
      </geometry>
      <material name="r_hand_middle_2_color">
        <color rgba="0.9 0.9 0.9 1"/>
      </material>
    </visual>
    <collision>
      <max_contacts>1</max_contacts>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 3.14159265358979"/>
      <geometry>
        <mesh filename="package://iCub/meshes/col_LeftMiddle2.dae" scale="1.0 1.0 1.0"/>
      </geometry>
    </collision>
  </link>
  <joint name="l_hand_middle_2_joint" type="revolute">
    <origin xyz="0.0258 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <parent link="l_hand_middle_1"/>
    <child link="l_hand_middle_2"/>
    <limit effort="50000" lower="0.0" upper="1.5707963267948966" velocity="50000"/>
    <dynamics friction="0.0"/>
  </joint>
  <link name="l_hand_middle_3">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="0.01"/>
      <inertia ixx="0.001" ixy="0.0" ixz="0.0" iyy="0.001" iyz="0.0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 3.14159265358979"/>
      <geometry>
        <mesh filename="package://iCub/meshes/full_LeftMiddle3.dae" scale="1.0 1.0 1.0"/>
      </geometry>
      <material name="r_hand_middle_3_color">
        <color rgba="0.9 0.9 0.9 1"/>
      </material>
    </visual>
    <collision>
      <max_contacts>1</max_contacts>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 3.14159265358979"/>
      <geometry>
        <mesh filename="package://iCub/meshes/col_LeftMiddle3.dae" scale="1.0 1.0 1.0"/>
      </geometry>
    </collision>
  </link>
  <joint name="l_hand_middle_3_joint" type="revolute">
    <origin xyz="0.024 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <parent link="l_hand_middle_2"/>
    <child link="l_hand_middle_3"/>
    <limit effort="50000" lower="0.0" upper="1.5707963267948966" velocity="50000"/>
    <dynamics friction="0.0"/>
  </joint>
  <link name="l_hand_middle_tip"/>
  <joint name="l_hand_middle_tip_joint" type="fixed">
    <origin xyz="0.0168 0.0 0.0" rpy="-1.5707963267948966 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <parent link="l_hand_middle_3"/>
    <child link="l_hand_middle_tip"/>
  </joint>
  <link name="l_hand_ring_0">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="0.01"/>
      <inertia ixx="0.001" ixy="0.0" ixz="0.0" iyy="0.001" iyz="0.0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <geometry>
        <mesh filename="package://iCub/meshes/full_LeftRing0.dae" scale="1.0 1.0 1.0"/>
      </geometry>
      <material name="r_hand_ring_0_color">
        <color rgba="0.9 0.9 0.9 1"/>
      </material>
    </visual>
    <collision>
      <max_contacts>1</max_contacts>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <geometry>
        <mesh filename="package://iCub/meshes/col_LeftRing0.dae" scale="1.0 1.0 1.0"/>
      </geometry>
    </collision>
  </link>
  <joint name="l_hand_ring_0_joint" type="revolute">
    <origin xyz="0.0606910842021855 0.00544320000002766 0.00865822622691899" rpy="-1.54796540941373 -2.98724958394586 3.05377499029481"/>
    <axis xyz="0.0 0.0 -1.0"/>
    <parent link="l_hand"/>
    <child link="l_hand_ring_0"/>
    <limit effort="50000" lower="0.0" upper="0.3490658503988659" velocity="50000"/>
    <dynamics friction="0.0"/>
  </joint>
  <link name="l_hand_ring_1">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="0.01"/>
      <inertia ixx="0.001" ixy="0.0" ixz="0.0" iyy="0.001" iyz="0.0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0.0 0.0 0.0" rpy="1.5707963267949 0.0 3.14159265358979"/>
      <geometry>
        <mesh filename="package://iCub/meshes/full_LeftRing1.dae" scale="1.0 1.0 1.0"/>
      </geometry>
      <material name="r_hand_ring_1_color">
        <color rgba="0.9 0.9 0.9 1"/>
      </material>
    </visual>
    <collision>
      <max_contacts>1</max_contacts>
      <origin xyz="0.0 0.0 0.0" rpy="1.5707963267949 0.0 3.14159265358979"/>
      <geometry>
        <mesh filename="package://iCub/meshes/col_LeftRing1.dae" scale="1.0 1.0 1.0"/>
      </geometry>
    </collision>
  </link>
  <joint name="l_hand_ring_1_joint" type="revolute">
    <origin xyz=" 0.0148 -0.00175 1.07156594925393e-19" rpy="1.5707963267949 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <parent link="l_hand_ring_0"/>
    <child link="l_hand_ring_1"/>
    <limit effort="50000" lower="0.0" upper="1.5707963267948966" velocity="50000"/>
    <dynamics friction="0.0"/>
  </joint>
  <link name="l_hand_ring_2">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="0.01"/>
      <inertia ixx="0.001" ixy="0.0" ixz="0.0" iyy="0.001" iyz="0.0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 3.14159265358979"/>
      <geometry>
        <mesh filename="package://iCub/meshes/full_LeftRing2.dae" scale="1.0 1.0 1.0"/>
      </geometry>
      <material name="r_hand_ring_2_color">
        <color rgba="0.9 0.9 0.9 1"/>
      </material>
    </visual>
    <collision>
      <max_contacts>1</max_contacts>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 3.14159265358979"/>
      <geometry>
        <mesh filename="package://iCub/meshes/col_LeftRing2.dae" scale="1.0 1.0 1.0"/>
      </geometry>
    </collision>
  </link>
  <joint name="l_hand_ring_2_joint" type="revolute">
    <origin xyz="0.0259 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <parent link="l_hand_ring_1"/>
    <child link="l_hand_ring_2"/>
    <limit effort="50000" lower="0.0" upper="1.5707963267948966" velocity="50000"/>
    <dynamics friction="0.0"/>
  </joint>
  <link name="l_hand_ring_3">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="0.01"/>
      <inertia ixx="0.001" ixy="0.0" ixz="0.0" iyy="0.001" iyz="0.0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0.0 0.0 0.0" rpy="3.14159265358979 0.0 3.14159265358979"/>
      <geometry>
        <mesh filename="package://iCub/meshes/full_LeftRing3.dae" scale="1.0 1.0 1.0"/>
      </geometry>
      <material name="r_hand_ring_3_color">
        <color rgba="0.9 0.9 0.9 1"/>
      </material>
    </visual>
    <collision>
      <max_contacts>1</max_contacts>
      <origin xyz="0.0 0.0 0.0" rpy="3.14159265358979 0.0 3.14159265358979"/>
      <geometry>
        <mesh filename="package://iCub/meshes/col_LeftRing3.dae" scale="1.0 1.0 1.0"/>
      </geometry>
    </collision>
  </link>
  <joint name="l_hand_ring_3_joint" type="revolute">
    <origin xyz="0.022 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <parent link="l_hand_ring_2"/>
    <child link="l_hand_ring_3"/>
    <limit effort="50000" lower="0.0" upper="1.5707963267948966" velocity="50000"/>
    <dynamics friction="0.0"/>
  </joint>
  <link name="l_hand_ring_tip"/>
  <joint name="l_hand_ring_tip_joint" type="fixed">
    <origin xyz="0.0168 0.0 0.0" rpy="-1.5707963267948966 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <parent link="l_hand_ring_3"/>
    <child link="l_hand_ring_tip"/>
  </joint>
  <link name="l_hand_little_0">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="0.01"/>
      <inertia ixx="0.001" ixy="0.0" ixz="0.0" iyy="0.001" iyz="0.0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0.0 0.0 0.0" rpy="-3.14159265358979 -1.5707963267949 1.5707963267949"/>
      <geometry>
        <mesh filename="package://iCub/meshes/full_LeftLittle0.dae" scale="1.0 1.0 1.0"/>
      </geometry>
      <material name="r_hand_little_0_color">
        <color rgba="0.9 0.9 0.9 1"/>
      </material>
    </visual>
    <collision>
      <max_contacts>1</max_contacts>
      <origin xyz="0.0 0.0 0.0" rpy="-3.14159265358979 -1.5707963267949 1.5707963267949"/>
      <geometry>
        <mesh filename="package://iCub/meshes/col_LeftLittle0.dae" scale="1.0 1.0 1.0"/>
      </geometry>
    </collision>
  </link>
  <joint name="l_hand_little_0_joint" type="revolute">
    <origin xyz="0.0636290045192898 0.00444320000012016 -0.0101109273024901" rpy="-1.54796540941373 -2.98724958394586 3.05377499029481"/>
    <axis xyz="0.0 0.0 -1.0"/>
    <parent link="l_hand"/>
    <child link="l_hand_little_0"/>
    <limit effort="50000" lower="0.0" upper="0.3490658503988659" velocity="50000"/>
    <dynamics friction="0.0"/>
  </joint>
  <link name="l_hand_little_1">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="0.01"/>
      <inertia ixx="0.001" ixy="0.0" ixz="0.0" iyy="0.001" iyz="0.0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 3.14159265358979 1.5707963267949"/>
      <geometry>
        <mesh filename="package://iCub/meshes/full_LeftLittle1.dae" scale="1.0 1.0 1.0"/>
      </geometry>
      <material name="r_hand_little_1_color">
        <color rgba="0.9 0.9 0.9 1"/>
      </material>
    </visual>
    <collision>
      <max_contacts>1</max_contacts>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 3.14159265358979 1.5707963267949"/>
      <geometry>
        <mesh filename="package://iCub/meshes/col_LeftLittle1.dae" scale="1.0 1.0 1.0"/>
      </geometry>
    </collision>
  </link>
  <joint name="l_hand_little_1_joint" type="revolute">
    <origin xyz="0.0148 0.00175 -1.07156594925393e-19" rpy="1.5707963267949 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <parent link="l_hand_little_0"/>
    <child link="l_hand_little_1"/>
    <limit effort="50000" lower="0.0" upper="1.5707963267948966" velocity="50000"/>
    <dynamics friction="0.0"/>
  </joint>
  <link name="l_hand_little_2">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="0.01"/>
      <inertia ixx="0.001" ixy="0.0" ixz="0.0" iyy="0.001" iyz="0.0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 3.14159265358979"/>
      <geometry>
        <mesh filename="package://iCub/meshes/full_LeftLittle2.dae" scale="1.0 1.0 1.0"/>
      </geometry>
      <material name="r_hand_little_2_color">
        <color rgba="0.9 0.9 0.9 1"/>
      </material>
    </visual>
    <collision>
      <max_contacts>1</max_contacts>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 3.14159265358979"/>
      <geometry>
        <mesh filename="package://iCub/meshes/col_LeftLittle2.dae" scale="1.0 1.0 1.0"/>
      </geometry>
    </collision>
  </link>
  <joint name="l_hand_little_2_joint" type="revolute">
    <origin xyz="0.0219 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <parent link="l_hand_little_1"/>
    <child link="l_hand_little_2"/>
    <limit effort="50000" lower="0.0" upper="1.5707963267948966" velocity="50000"/>
    <dynamics friction="0.0"/>
  </joint>
  <link name="l_hand_little_3">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="0.01"/>
      <inertia ixx="0.001" ixy="0.0" ixz="0.0" iyy="0.001" iyz="0.0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0.0 0.0 0.0" rpy="3.14159265358979 0.0 3.14159265358979"/>
      <geometry>
        <mesh filename="package://iCub/meshes/full_LeftLittle3.dae" scale="1.0 1.0 1.0"/>
      </geometry>
      <material name="r_hand_little_3_color">
        <color rgba="0.9 0.9 0.9 1"/>
      </material>
    </visual>
    <collision>
      <max_contacts>1</max_contacts>
      <origin xyz="0.0 0.0 0.0" rpy="3.14159265358979 0.0 3.14159265358979"/>
      <geometry>
        <mesh filename="package://iCub/meshes/col_LeftLittle3.dae" scale="1.0 1.0 1.0"/>
      </geometry>
    </collision>
  </link>
  <joint name="l_hand_little_3_joint" type="revolute">
    <origin xyz="0.019 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <parent link="l_hand_little_2"/>
    <child link="l_hand_little_3"/>
    <limit effort="50000" lower="0.0" upper="1.5707963267948966" velocity="50000"/>
    <dynamics friction="0.0"/>
  </joint>
  <link name="l_hand_little_tip"/>
  <joint name="l_hand_little_tip_joint" type="fixed">
    <origin xyz="0.0168 0.0 0.0" rpy="-1.5707963267948966 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <parent link="l_hand_little_3"/>
    <child link="l_hand_little_tip"/>
  </joint>
  <link name="neck_1">
    <inertial>
      <origin xyz="0.0143705608 0.006567 -0.0063842" rpy="0 0 0"/>
      <mass value="0.125793"/>
      <inertia ixx="0.01" ixy="8.09156e-08" ixz="-3.74998e-08" iyy="0.01" iyz="9.39717e-06" izz="0.01"/>
    </inertial>
    <visual>
      <origin xyz="0.0142999998093 -0.079997 -0.0295008" rpy="0 0 0"/>
      <geometry>
        <mesh filename="package://iCub/meshes/simmechanics/sim_sea_2-5_neck_1_prt-binary.stl" scale="0.001 0.001 0.001"/>
      </geometry>
      <material name="neck_1_color">
        <color rgba="0.9 0.9 0.9 1"/>
      </material>
    </visual>
    <collision>
      <origin xyz="0.0142999998093 -0.079997 -0.0295008" rpy="0 0 0"/>
      <geometry>
        <mesh filename="package://iCub/meshes/simmechanics/sim_sea_2-5_neck_1_prt-binary.stl" scale="0.001 0.001 0.001"/>
      </geometry>
    </collision>
  </link>
  <joint name="neck_pitch" type="revolute">
    <origin xyz="-0.0142999998093 0.172797 0.0053118" rpy="0 0 0"/>
    <axis xyz="-1.0 0.0 0.0"/>
    <parent link="chest"/>
    <child link="neck_1"/>
    <limit effort="50000" lower="-0.698131700798" upper="0.383972435439" velocity="50000"/>
    <dynamics damping="1.0" friction="0.0"/>
  </joint>
  <link name="neck_2">
    <inertial>
      <origin xyz="-8.8573009265e-05 0.035225 -0.01954527" rpy="0 0 0"/>
      <mass value="0.177087"/>
      <inertia ixx="0.01" ixy="-5.25591e-07" ixz="4.68307e-07" iyy="0.01" iyz="9.81476e-06" izz="0.01"/>
    </inertial>
    <visual>
      <origin xyz="0 -0.089497 -0.05030077" rpy="0 0 0"/>
      <geometry>
        <mesh filename="package://iCub/meshes/simmechanics/sim_sea_2-5_neck_2_prt-binary.stl" scale="0.001 0.001 0.001"/>
      </geometry>
      <material name="neck_2_color">
        <color rgba="0.9 0.9 0.9 1"/>
      </material>
    </visual>
    <collision>
      <origin xyz="0 -0.089497 -0.05030077" rpy="0 0 0"/>
      <geometry>
        <mesh filename="package://iCub/meshes/simmechanics/sim_sea_2-5_neck_2_prt-binary.stl" scale="0.001 0.001 0.001"/>
      </geometry>
    </collision>
  </link>
  <joint name="neck_roll" type="revolute">
    <origin xyz="0.0142999998093 0.0095 0.02079997" rpy="0 0 0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <parent link="neck_1"/>
    <child link="neck_2"/>
    <limit effort="50000" lower="-0.349065850399" upper="0.349065850399" velocity="50000"/>
    <dynamics damping="1.0" friction="0.0"/>
  </joint>
  <link name="head">
    <inertial>
      <origin xyz="-0.000574157809265 0.113511 -0.0075392" rpy="0 0 0"/>
      <mass value="1.50691"/>
      <inertia ixx="0.00680478" ixy="-1.60267e-05" ixz="7.28166e-05" iyy="0.00634736" iyz="0.000292091" izz="0.00478116"/>
    </inertial>
    <visual>
      <origin xyz="0 -0.067153 -0.0295008" rpy="0 0 0"/>
      <geometry>
        <mesh filename="package://iCub/meshes/simmechanics/sim_sea_2-5_head_prt-binary.stl" scale="0.001 0.001 0.001"/>
      </geometry>
      <material name="head_color">
        <color rgba="1 1 1 1"/>
      </material>
    </visual>
    <collision>
      <origin xyz="0 -0.067153 -0.0295008" rpy="0 0 0"/>
      <geometry>
        <mesh filename="package://iCub/meshes/simmechanics/sim_sea_2-5_head_prt-binary.stl" scale="0.001 0.001 0.001"/>
      </geometry>
    </collision>
  </link>
  <joint name="neck_yaw" type="revolute">
    <origin xyz="0 -0.022344 -0.02079997" rpy="0 0 0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <parent link="neck_2"/>
    <child link="head"/>
    <limit effort="50000" lower="-0.872664625997" upper="0.872664625997" velocity="50000"/>
    <dynamics damping="1.0" friction="0.0"/>
  </joint>
  <link name="head_imu_0"/>
  <joint name="head_imu_0_fixed_joint" type="fixed">
    <origin xyz="0.009500000190735 0.133444 0.009299999999999996" rpy="-1.5707963267948961 1.570796326794896 0"/>
    <parent link="head"/>
    <child link="head_imu_0"/>
    <dynamics damping="0.1"/>
  </joint>
  <link name="eyes_tilt_frame">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="0.001" ixy="0.0" ixz="0.0" iyy="0.001" iyz="0.0" izz="0.001"/>
    </inertial>
  </link>
  <joint name="eyes_tilt" type="revolute">
    <origin xyz="1.90392435799427e-10 0.104896999999692 0.0455907000018309" rpy="-2.35618706953753 1.57079632678797 0.785405584052268"/>
    <axis xyz="0.0 0.0 1.0"/>
    <parent link="head"/>
    <child link="eyes_tilt_frame"/>
    <limit effort="50000" lower="-0.5235987755982988" upper="0.5235987755982988" velocity="50000"/>
  </joint>
  <link name="l_eye">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0 0 0"/>
      <mass value="0.01"/>
      <inertia ixx="0.001" ixy="0.0" ixz="0.0" iyy="0.001" iyz="0.0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0.0 0.0 0.01" rpy="0.0 0.0 0.0"/>
      <geometry>
        <sphere radius="0.02"/>
      </geometry>
      <material name="l_eye_color">
        <color rgba="1.0 1.0 1.0 1"/>
      </material>
    </visual>
    <visual>
      <origin xyz="0.0 0.0 0.03" rpy="0 0 0"/>
      <geometry>
        <cylinder length="0.001" radius="0.005"/>
      </geometry>
      <material name="l_eye_pupil_color">
        <color rgba="0.1 0.1 0.1 1"/>
      </material>
    </visual>
  </link>
  <joint name="l_eye_pan_joint" type="revolute">
    <origin xyz="0.0 0.0 -0.034" rpy="0.0 -1.5707963267949 0.0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <parent link="eyes_tilt_frame"/>
    <child link="l_eye"/>
    <limit effort="50000" lower="-0.5235987755982988" upper="0.9599310885968813" velocity="50000"/>
  </joint>
  <link name="r_eye">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0 0 0"/>
      <mass value="0.01"/>
      <inertia ixx="0.001" ixy="0.0" ixz="0.0" iyy="0.001" iyz="0.0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0.0 0.0 0.01" rpy="0.0 0.0 0.0"/>
      <geometry>
        <sphere radius="0.02"/>
      </geometry>
      <material name="r_eye_color">
        <color rgba="1.0 1.0 1.0 1"/>
      </material>
    </visual>
    <visual>
      <origin xyz="0.0 0.0 0.03" rpy="0 0 0"/>
      <geometry>
        <cylinder length="0.001" radius="0.005"/>
      </geometry>
      <material name="r_eye_pupil_color">
        <color rgba="0.1 0.1 0.1 1"/>
      </material>
    </visual>
  </link>
  <joint name="r_eye_pan_joint" type="revolute">
    <origin xyz="0.0 0.0 0.034" rpy="0.0 -1.5707963267949 0.0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <parent link="eyes_tilt_frame"/>
    <child link="r_eye"/>
    <limit effort="50000" lower="-0.9599310885968813" upper="0.5235987755982988" velocity="50000"/>
  </joint>
  <link name="l_foot_dh_frame"/>
  <joint name="l_foot_dh_frame_fixed_joint" type="fixed">
    <origin xyz="0.0 0 0.004" rpy="0 1.5708 0"/>
    <axis xyz="0 0 0"/>
    <parent link="l_foot"/>
    <child link="l_foot_dh_frame"/>
  </joint>
  <link name="r_foot_dh_frame"/>
  <joint name="r_foot_dh_frame_fixed_joint" type="fixed">
    <origin xyz="0.0 0 0.004" rpy="0 1.5708 0"/>
    <axis xyz="0 0 0"/>
    <parent link="r_foot"/>
    <child link="r_foot_dh_frame"/>
  </joint>
<gazebo reference="r_arm_ft_sensor">
  <preserveFixedJoint>true</preserveFixedJoint>
  <!-- For compatibility with SDFormat < 4.4 -->
  <disableFixedJointLumping>true</disableFixedJointLumping>
</gazebo>
<gazebo reference="l_arm_ft_sensor">
  <preserveFixedJoint>true</preserveFixedJoint>
  <!-- For compatibility with SDFormat < 4.4 -->
  <disableFixedJointLumping>true</disableFixedJointLumping>
</gazebo>
<gazebo reference="r_leg_ft_sensor">
  <preserveFixedJoint>true</preserveFixedJoint>
  <!-- For compatibility with SDFormat < 4.4 -->
  <disableFixedJointLumping>true</disableFixedJointLumping>
</gazebo>
<gazebo reference="l_leg_ft_sensor">
  <preserveFixedJoint>true</preserveFixedJoint>
  <!-- For compatibility with SDFormat < 4.4 -->
  <disableFixedJointLumping>true</disableFixedJointLumping>
</gazebo>
<gazebo reference="r_foot_ft_sensor">
  <preserveFixedJoint>true</preserveFixedJoint>
  <!-- For compatibility with SDFormat < 4.4 -->
  <disableFixedJointLumping>true</disableFixedJointLumping>
</gazebo>
<gazebo reference="l_foot_ft_sensor">
  <preserveFixedJoint>true</preserveFixedJoint>
  <!-- For compatibility with SDFormat < 4.4 -->
  <disableFixedJointLumping>true</disableFixedJointLumping>
</gazebo>
<gazebo reference="l_foot">
  <collision> <surface> <bounce>
    <restitution_coefficient>0</restitution_coefficient>
    <threshold>100000</threshold>
  </bounce> </surface> </collision>
  <maxContacts>4</maxContacts>
  <kp>18000000</kp>
  <kd>100</kd>
  <maxVel>100</maxVel>
  <minDepth>0.0001</minDepth>
  <mu1>1</mu1>
  <mu2>1</mu2>
  <fdir1>0 0 0</fdir1>
</gazebo>
<gazebo reference="r_foot">
  <collision> <surface> <bounce>
    <restitution_coefficient>0</restitution_coefficient>
    <threshold>100000</threshold>
  </bounce> </surface> </collision>
  <maxContacts>4</maxContacts>
  <kp>18000000</kp>
  <kd>100</kd>
  <maxVel>100</maxVel>
  <minDepth>0.0001</minDepth>
  <mu1>1</mu1>
  <mu2>1</mu2>
  <fdir1>0 0 0</fdir1>
</gazebo>
<gazebo reference="head">
  <sensor name="head_imu_0" type="imu">
    <always_on>1</always_on>
    <update_rate>100</update_rate>
    <pose>0.009500000190735 0.133444 0.009299999999999996 -1.5707963267948963 1.5707963267948963 0.0</pose>
    <plugin name="iCub_yarp_gazebo_plugin_IMU" filename="libgazebo_yarp_imu.so">
      <yarpConfigurationFile>model://iCub/conf/gazebo_icub_inertial.ini</yarpConfigurationFile>
    </plugin>
  </sensor>
</gazebo>
<sensor name="head_imu_0" type="accelerometer">
  <parent link="head"/>
  <origin rpy="-1.5707963267948963 1.5707963267948963 0.0" xyz="0.009500000190735 0.133444 0.009299999999999996"/>
</sensor>
<gazebo>
  <plugin name="controlboard_torso" filename="libgazebo_yarp_controlboard.so">
    <yarpConfigurationFile>model://iCub/conf/gazebo_icub_torso.ini</yarpConfigurationFile>
  </plugin>
 <plugin name="controlboard_head" filename="libgazebo_yarp_controlboard.so">
   <yarpConfigurationFile>model://iCub/conf/gazebo_icub_head_without_eyes.ini</yarpConfigurationFile>
 </plugin>
 <plugin name="controlboard_head" filename="libgazebo_yarp_controlboard.so">
   <yarpConfigurationFile>model://iCub/conf_manual/iCubGazeboV2_5_visuomanip/gazebo_icub_eyes.ini</yarpConfigurationFile>
 </plugin>
  <plugin name="controlboard_left_arm_no_hand" filename="libgazebo_yarp_controlboard.so">
    <yarpConfigurationFile>model://iCub/conf/gazebo_icub_left_arm_no_hand_for_no_hand_model.ini</yarpConfigurationFile>
    <initialConfiguration>-0.52 0.52 0 0.785 0 0 0.0</initialConfiguration>
  </plugin>
  <plugin name='controlboard_left_hand_finger' filename='libgazebo_yarp_controlboard.so'>
    <yarpConfigurationFile>model://iCub/conf_manual/iCubGazeboV2_5_visuomanip/gazebo_icub_left_hand_finger.ini</yarpConfigurationFile>
  </plugin>
  <plugin name='controlboard_left_hand_thumb' filename='libgazebo_yarp_controlboard.so'>
    <yarpConfigurationFile>model://iCub/conf_manual/iCubGazeboV2_5_visuomanip/gazebo_icub_left_hand_thumb.ini</yarpConfigurationFile>
  </plugin>
  <plugin name='controlboard_left_hand_index' filename='libgazebo_yarp_controlboard.so'>
    <yarpConfigurationFile>model://iCub/conf_manual/iCubGazeboV2_5_visuomanip/gazebo_icub_left_hand_index.ini</yarpConfigurationFile>
  </plugin>
  <plugin name='controlboard_left_hand_middle' filename='libgazebo_yarp_controlboard.so'>
    <yarpConfigurationFile>model://iCub/conf_manual/iCubGazeboV2_5_visuomanip/gazebo_icub_left_hand_middle.ini</yarpConfigurationFile>
  </plugin>
  <plugin name='controlboard_left_hand_pinky' filename='libgazebo_yarp_controlboard.so'>
    <yarpConfigurationFile>model://iCub/conf_manual/iCubGazeboV2_5_visuomanip/gazebo_icub_left_hand_pinky.ini</yarpConfigurationFile>
  </plugin>
  <plugin name='mais_left_hand' filename='libgazebo_yarp_maissensor.so'>
    <yarpConfigurationFile>model://iCub/conf_manual/iCubGazeboV2_5_visuomanip/gazebo_icub_left_hand_mais.ini</yarpConfigurationFile>
  </plugin>
  <plugin name="controlboard_right_arm_no_hand" filename="libgazebo_yarp_controlboard.so">
    <yarpConfigurationFile>model://iCub/conf/gazebo_icub_right_arm_no_hand_for_no_hand_model.ini</yarpConfigurationFile>
    <initialConfiguration>-0.52 0.52 0 0.785 0 0 0.0</initialConfiguration>
  </plugin>
  <plugin name='controlboard_right_hand_finger' filename='libgazebo_yarp_controlboard.so'>
    <yarpConfigurationFile>model://iCub/conf_manual/iCubGazeboV2_5_visuomanip/gazebo_icub_right_hand_finger.ini</yarpConfigurationFile>
  </plugin>
  <plugin name='controlboard_right_hand_thumb' filename='libgazebo_yarp_controlboard.so'>
    <yarpConfigurationFile>model://iCub/conf_manual/iCubGazeboV2_5_visuomanip/gazebo_icub_right_hand_thumb.ini</yarpConfigurationFile>
  </plugin>
  <plugin name='controlboard_right_hand_index' filename='libgazebo_yarp_controlboard.so'>
    <yarpConfigurationFile>model://iCub/conf_manual/iCubGazeboV2_5_visuomanip/gazebo_icub_right_hand_index.ini</yarpConfigurationFile>
  </plugin>
  <plugin name='controlboard_right_hand_middle' filename='libgazebo_yarp_controlboard.so'>
    <yarpConfigurationFile>model://iCub/conf_manual/iCubGazeboV2_5_visuomanip/gazebo_icub_right_hand_middle.ini</yarpConfigurationFile>
  </plugin>
  <plugin name='controlboard_right_hand_pinky' filename='libgazebo_yarp_controlboard.so'>
    <yarpConfigurationFile>model://iCub/conf_manual/iCubGazeboV2_5_visuomanip/gazebo_icub_right_hand_pinky.ini</yarpConfigurationFile>
  </plugin>
  <plugin name='mais_right_hand' filename='libgazebo_yarp_maissensor.so'>
    <yarpConfigurationFile>model://iCub/conf_manual/iCubGazeboV2_5_visuomanip/gazebo_icub_right_hand_mais.ini</yarpConfigurationFile>
  </plugin>
  <plugin name="robotinterface" filename="libgazebo_yarp_robotinterface.so"> ￼
    <yarpRobotInterfaceConfigurationFile>model://iCub/conf_manual/iCubGazeboV2_5_visuomanip/icub.xml</yarpRobotInterfaceConfigurationFile>
  </plugin>
</gazebo>
<gazebo>
  <plugin name="gzyarp::ControlBoard" filename="gz-sim-yarp-controlboard-system">
    <yarpConfigurationFile>model://iCub/conf/gazebo_icub_torso.ini</yarpConfigurationFile>
  </plugin>
  <plugin name="gzyarp::ControlBoard" filename="gz-sim-yarp-controlboard-system">
    <yarpConfigurationFile>model://iCub/conf/gazebo_icub_head_without_eyes.ini</yarpConfigurationFile>
  </plugin>
  <plugin name="gzyarp::ControlBoard" filename="gz-sim-yarp-controlboard-system">
    <yarpConfigurationFile>model://iCub/conf_manual/iCubGazeboV2_5_visuomanip/gazebo_icub_eyes.ini</yarpConfigurationFile>
  </plugin>
  <plugin name="gzyarp::ControlBoard" filename="gz-sim-yarp-controlboard-system">
    <yarpConfigurationFile>model://iCub/conf/gazebo_icub_left_arm_no_hand_for_no_hand_model.ini</yarpConfigurationFile>
    <initialConfiguration>-0.52 0.52 0 0.785 0 0 0.0</initialConfiguration>
  </plugin>
  <plugin name='gzyarp::ControlBoard' filename='gz-sim-yarp-controlboard-system'>
    <yarpConfigurationFile>model://iCub/conf_manual/iCubGazeboV2_5_visuomanip/gazebo_icub_left_hand.ini</yarpConfigurationFile>
  </plugin>
  <plugin name="gzyarp::ControlBoard" filename="gz-sim-yarp-controlboard-system">
    <yarpConfigurationFile>model://iCub/conf/gazebo_icub_right_arm_no_hand_for_no_hand_model.ini</yarpConfigurationFile>
    <initialConfiguration>-0.52 0.52 0 0.785 0 0 0.0</initialConfiguration>
  </plugin>
  <plugin name='gzyarp::ControlBoard' filename='gz-sim-yarp-controlboard-system'>
    <yarpConfigurationFile>model://iCub/conf_manual/iCubGazeboV2_5_visuomanip/gazebo_icub_right_hand.ini</yarpConfigurationFile>
  </plugin>
  <plugin name="gzyarp::ControlBoard" filename="gz-sim-yarp-controlboard-system">
    <yarpConfigurationFile>model://iCub/conf/gazebo_icub_right_leg.ini</yarpConfigurationFile>
  </plugin>
  <plugin name="gzyarp::ControlBoard" filename="gz-sim-yarp-controlboard-system">
    <yarpConfigurationFile>model://iCub/conf/gazebo_icub_left_leg.ini</yarpConfigurationFile>
  </plugin>
</gazebo>
<gazebo>
  <plugin name="gzyarp::Camera" filename="gz-sim-yarp-camera-system">
    <yarpConfigurationFile>model://iCub/conf_manual/iCubGazeboV2_5_visuomanip/gazebo_icub_left_camera_rgbd.ini</yarpConfigurationFile>
  </plugin>
  <plugin name="gzyarp::Camera" filename="gz-sim-yarp-camera-system">
    <yarpConfigurationFile>model://iCub/conf_manual/iCubGazeboV2_5_visuomanip/gazebo_icub_right_camera_rgb.ini</yarpConfigurationFile>
  </plugin>
</gazebo>
<gazebo>
  <plugin name="gzyarp::Imu" filename="gz-sim-yarp-imu-system">
    <yarpConfigurationFile>model://iCub/conf/gazebo_icub_inertial.ini</yarpConfigurationFile>
  </plugin>
</gazebo>
<gazebo>
  <plugin name="gzyarp::RobotInterface" filename="gz-sim-yarp-robotinterface-system">
    <yarpRobotInterfaceConfigurationFile>model://iCub/conf_manual/iCubGazeboV2_5_visuomanip/icub_gz-sim.xml</yarpRobotInterfaceConfigurationFile>
  </plugin>
</gazebo>
<gazebo reference="r_hip_pitch">
   <implicitSpringDamper>1</implicitSpringDamper>
</gazebo>
<gazebo reference="r_hip_roll">
   <implicitSpringDamper>1</implicitSpringDamper>
</gazebo>
<gazebo reference="r_hip_yaw">
   <implicitSpringDamper>1</implicitSpringDamper>
</gazebo>
<gazebo reference="r_knee">
   <implicitSpringDamper>1</implicitSpringDamper>
</gazebo>
<gazebo reference="r_ankle_pitch">
   <implicitSpringDamper>1</implicitSpringDamper>
</gazebo>
<gazebo reference="r_ankle_roll">
   <implicitSpringDamper>1</implicitSpringDamper>
</gazebo>
<gazebo reference="l_hip_pitch">
   <implicitSpringDamper>1</implicitSpringDamper>
</gazebo>
<gazebo reference="l_hip_roll">
   <implicitSpringDamper>1</implicitSpringDamper>
</gazebo>
<gazebo reference="l_hip_yaw">
   <implicitSpringDamper>1</implicitSpringDamper>
</gazebo>
<gazebo reference="l_knee">
   <implicitSpringDamper>1</implicitSpringDamper>
</gazebo>
<gazebo reference="l_ankle_pitch">
   <implicitSpringDamper>1</implicitSpringDamper>
</gazebo>
<gazebo reference="l_ankle_roll">
   <implicitSpringDamper>1</implicitSpringDamper>
</gazebo>
<gazebo reference="torso_pitch">
   <implicitSpringDamper>1</implicitSpringDamper>
</gazebo>
<gazebo reference="torso_roll">
   <implicitSpringDamper>1</implicitSpringDamper>
</gazebo>
<gazebo reference="torso_yaw">
   <implicitSpringDamper>1</implicitSpringDamper>
</gazebo>
<gazebo reference="r_shoulder_pitch">
   <implicitSpringDamper>1</implicitSpringDamper>
</gazebo>
<gazebo reference="r_shoulder_roll">
   <implicitSpringDamper>1</implicitSpringDamper>
</gazebo>
<gazebo reference="r_shoulder_yaw">
   <implicitSpringDamper>1</implicitSpringDamper>
</gazebo>
<gazebo reference="r_elbow">
   <implicitSpringDamper>1</implicitSpringDamper>
</gazebo>
<gazebo reference="r_wrist_prosup">
   <implicitSpringDamper>1</implicitSpringDamper>
</gazebo>
<gazebo reference="r_wrist_pitch">
   <implicitSpringDamper>1</implicitSpringDamper>
</gazebo>
<gazebo reference="r_wrist_yaw">
   <implicitSpringDamper>1</implicitSpringDamper>
</gazebo>
<gazebo reference="l_shoulder_pitch">
   <implicitSpringDamper>1</implicitSpringDamper>
</gazebo>
<gazebo reference="l_shoulder_roll">
   <implicitSpringDamper>1</implicitSpringDamper>
</gazebo>
<gazebo reference="l_shoulder_yaw">
   <implicitSpringDamper>1</implicitSpringDamper>
</gazebo>
<gazebo reference="l_elbow">
   <implicitSpringDamper>1</implicitSpringDamper>
</gazebo>
<gazebo reference="l_wrist_prosup">
   <implicitSpringDamper>1</implicitSpringDamper>
</gazebo>
<gazebo reference="l_wrist_pitch">
   <implicitSpringDamper>1</implicitSpringDamper>
</gazebo>
<gazebo reference="l_wrist_yaw">
   <implicitSpringDamper>1</implicitSpringDamper>
</gazebo>
<gazebo reference="neck_pitch">
   <implicitSpringDamper>1</implicitSpringDamper>
</gazebo>
<gazebo reference="neck_roll">
   <implicitSpringDamper>1</implicitSpringDamper>
</gazebo>
<gazebo reference="neck_yaw">
   <implicitSpringDamper>1</implicitSpringDamper>
</gazebo>
<gazebo reference="r_hand_thumb_3">
  <collision>
    <surface>
      <friction>
        <ode>
          <mu>5.0</mu>
          <mu2>5.0</mu2>
        </ode>
      </friction>
    </surface>
  </collision>
</gazebo>
<gazebo reference="r_hand_index_3">
  <collision>
    <surface>
      <friction>
        <ode>
          <mu>5.0</mu>
          <mu2>5.0</mu2>
        </ode>
      </friction>
    </surface>
  </collision>
</gazebo>
<gazebo reference="r_hand_middle_3">
  <collision>
    <surface>
      <friction>
        <ode>
          <mu>5.0</mu>
          <mu2>5.0</mu2>
        </ode>
      </friction>
    </surface>
  </collision>
</gazebo>
<gazebo reference="r_hand_ring_3">
  <collision>
    <surface>
      <friction>
        <ode>
          <mu>5.0</mu>
          <mu2>5.0</mu2>
        </ode>
      </friction>
    </surface>
  </collision>
</gazebo>
<gazebo reference="r_hand_little_3">
  <collision>
    <surface>
      <friction>
        <ode>
          <mu>5.0</mu>
          <mu2>5.0</mu2>
        </ode>
      </friction>
    </surface>
  </collision>
</gazebo>
<gazebo reference="l_hand_thumb_3">
  <collision>
    <surface>
      <friction>
        <ode>
          <mu>5.0</mu>
          <mu2>5.0</mu2>
        </ode>
      </friction>
    </surface>
  </collision>
</gazebo>
<gazebo reference="l_hand_index_3">
  <collision>
    <surface>
      <friction>
        <ode>
          <mu>5.0</mu>
          <mu2>5.0</mu2>
        </ode>
      </friction>
    </surface>
  </collision>
</gazebo>
<gazebo reference="l_hand_middle_3">
  <collision>
    <surface>
      <friction>
        <ode>
          <mu>5.0</mu>
          <mu2>5.0</mu2>
        </ode>
      </friction>
    </surface>
  </collision>
</gazebo>
<gazebo reference="l_hand_ring_3">
  <collision>
    <surface>
      <friction>
        <ode>
          <mu>5.0</mu>
          <mu2>5.0</mu2>
        </ode>
      </friction>
    </surface>
  </collision>
</gazebo>
<gazebo reference="l_hand_little_3">
  <collision>
    <surface>
      <friction>
        <ode>
          <mu>5.0</mu>
          <mu2>5.0</mu2>
        </ode>
      </friction>
    </surface>
  </collision>
</gazebo>
<gazebo reference="l_eye">
  <sensor name="left_camera_rgb" type="camera">
    <pose>0.0 0.0 0.0 0.0 -1.57 1.57</pose>
    <camera>
      <!-- please use these intrinsic parameters -->
      <!-- fx = fy = 343.12110728152936, cx = 160.0, cy = 120.0 -->
      <horizontal_fov>0.8726646259971648</horizontal_fov>
      <image>
        <width>320</width>
        <height>240</height>
      </image>
      <clip>
        <near>0.1</near>
        <far>100</far>
      </clip>
    </camera>
    <always_on>1</always_on>
    <update_rate>30</update_rate>
    <visualize>false</visualize>
  </sensor>
  <sensor name="left_camera_depth" type="depth">
    <pose>0.0 0.0 0.0 0.0 -1.57 1.57</pose>
    <camera>
      <!-- please use these intrinsic parameters -->
      <!-- fx = fy = 343.12110728152936, cx = 160.0, cy = 120.0 -->
      <horizontal_fov>0.8726646259971648</horizontal_fov>
      <image>
        <width>320</width>
        <height>240</height>
      </image>
      <clip>
        <near>0.1</near>
        <far>100</far>
      </clip>
    </camera>
    <always_on>1</always_on>
    <update_rate>30</update_rate>
    <visualize>false</visualize>
    <plugin filename="libgazebo_yarp_depthCamera.so" name="left_camera_rgbd_plugin">
      <yarpConfigurationFile>model://iCub/conf_manual/iCubGazeboV2_5_visuomanip/gazebo_icub_left_camera_rgbd.ini</yarpConfigurationFile>
    </plugin>
</sensor>
</gazebo>
<gazebo reference="r_eye">
  <sensor name="right_camera_rgb" type="camera">
    <pose>0.0 0.0 0.0 0.0 -1.57 1.57</pose>
    <camera>
      <!-- please use these intrinsic parameters -->
      <!-- fx = fy = 343.12110728152936, cx = 160.0, cy = 120.0 -->
      <horizontal_fov>0.8726646259971648</horizontal_fov>
      <image>
        <width>320</width>
        <height>240</height>
        <format>R8G8B8</format>
      </image>
      <clip>
        <near>0.1</near>
        <far>100</far>
      </clip>
    </camera>
    <always_on>1</always_on>
    <update_rate>30</update_rate>
    <visualize>false</visualize>
    <plugin filename="libgazebo_yarp_camera.so" name="right_camera_rgb_plugin">
      <yarpConfigurationFile>model://iCub/conf_manual/iCubGazeboV2_5_visuomanip/gazebo_icub_right_camera_rgb.ini</yarpConfigurationFile>
    </plugin>
  </sensor>
</gazebo>
<gazebo>
  <pose>0.0 0.0 0.63 0.0 0.0 3.14159265359</pose>
</gazebo>
</robot>
