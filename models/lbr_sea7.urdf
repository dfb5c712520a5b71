<?xml version="1.0"?>
<!-- A 7-joint series-elastic arm of the KUKA LBR iiwa 7 R800 class (torque-controlled lightweight
     arm, 7 revolute joints, 800 mm reach). Rigid-body part only; the series-elastic actuators,
     sensors and design weights are in lbr_sea7.yaml. Where each figure comes from:
     docs/robot-parameters.md, "The 7-joint arm (lbr_sea7)".
     - Joint frames, axes and segment lengths: the KUKA LBR iiwa 7 R800's published dimensions
       (base to shoulder 0.34 m, shoulder to elbow 0.40 m, elbow to wrist 0.40 m, wrist to flange
       0.126 m), split over the joint frames as in the iiwa_stack ROS description
       (IFL-CAMP/iiwa_stack, iiwa_description/urdf/iiwa7.xacro), whose rpy values of pi/2 and pi
       are written out here.
     - Link masses, centres of mass and inertias: that same description (iiwa7.xacro); they are
       its authors' estimates for simulation, not an identification of the arm (17.5 kg for
       links 1-7; KUKA gives 23.9 kg for the whole arm including its 5 kg base).
     Home posture = all angles zero = the LBR's joint angles (0, 45, 0, -90, 0, 45, 0) deg, written
     into the frames of j2, j4 and j6 (each rotated about its own axis by that angle): the upper arm
     leans 45 deg forward, the forearm 45 deg down, the flange points straight down at
     (0.566, 0, 0.214) m. Chosen: the LBR's own zero (the arm straight up) puts the axes of j1, j3,
     j5 and j7 on one line, a singular posture in which their motions cannot be told apart and a
     design linearized there is meaningless. Gravity is along -z of the base frame (lbr_sea7.yaml). Inertias are about each link's centre
     of mass, in the link's own frame; all joints turn about their frame's z axis. -->
<robot name="lbr_sea7">
  <link name="base"/>

  <link name="link1">
    <inertial>
      <origin xyz="0 -0.03 0.12" rpy="0 0 0"/>
      <mass value="4.0"/>
      <inertia ixx="0.1" iyy="0.09" izz="0.02" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <link name="link2">
    <inertial>
      <origin xyz="0.0003 0.059 0.042" rpy="0 0 0"/>
      <mass value="4.0"/>
      <inertia ixx="0.05" iyy="0.018" izz="0.044" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <link name="link3">
    <inertial>
      <origin xyz="0 0.03 0.13" rpy="0 0 0"/>
      <mass value="3.0"/>
      <inertia ixx="0.08" iyy="0.075" izz="0.01" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <link name="link4">
    <inertial>
      <origin xyz="0 0.067 0.034" rpy="0 0 0"/>
      <mass value="2.7"/>
      <inertia ixx="0.03" iyy="0.01" izz="0.029" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <link name="link5">
    <inertial>
      <origin xyz="0.0001 0.021 0.076" rpy="0 0 0"/>
      <mass value="1.7"/>
      <inertia ixx="0.02" iyy="0.018" izz="0.005" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <link name="link6">
    <inertial>
      <origin xyz="0 0.0006 0.0004" rpy="0 0 0"/>
      <mass value="1.8"/>
      <inertia ixx="0.005" iyy="0.0036" izz="0.0047" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <link name="link7">
    <!-- the flange (no tool) -->
    <inertial>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.001" iyy="0.001" izz="0.001" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <!-- massless tool point at the flange, 0.045 m beyond joint 7's frame -->
  <link name="tool"/>

  <joint name="j1" type="revolute">
    <!-- A1: base roll -->
    <parent link="base"/>
    <child link="link1"/>
    <origin xyz="0 0 0.15" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9671" upper="2.9671" effort="176" velocity="1.7104"/>
  </joint>
  <joint name="j2" type="revolute">
    <!-- A2: shoulder pitch -->
    <parent link="link1"/>
    <child link="link2"/>
    <!-- the LBR's frame rotated by its home angle +45 deg about the joint axis (limits -120..120
         deg of the LBR's angle, here -165..75 deg) -->
    <origin xyz="0 0 0.19" rpy="1.570796326794897 -0.7853981633974483 3.141592653589793"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8798" upper="1.3090" effort="176" velocity="1.7104"/>
  </joint>
  <joint name="j3" type="revolute">
    <!-- A3: upper-arm roll -->
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0 0.21 0" rpy="1.5707963267948966 0 3.141592653589793"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9671" upper="2.9671" effort="110" velocity="1.7453"/>
  </joint>
  <joint name="j4" type="revolute">
    <!-- A4: elbow pitch -->
    <parent link="link3"/>
    <child link="link4"/>
    <!-- rotated by its home angle -90 deg (LBR limits -120..120 deg, here -30..210 deg) -->
    <origin xyz="0 0 0.19" rpy="1.570796326794897 1.570796326794897 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.5236" upper="3.6652" effort="110" velocity="2.2689"/>
  </joint>
  <joint name="j5" type="revolute">
    <!-- A5: forearm roll -->
    <parent link="link4"/>
    <child link="link5"/>
    <origin xyz="0 0.21 0" rpy="-1.5707963267948966 3.141592653589793 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9671" upper="2.9671" effort="110" velocity="2.4435"/>
  </joint>
  <joint name="j6" type="revolute">
    <!-- A6: wrist pitch -->
    <parent link="link5"/>
    <child link="link6"/>
    <!-- rotated by its home angle +45 deg (LBR limits -120..120 deg, here -165..75 deg) -->
    <origin xyz="0 0.0607 0.19" rpy="1.570796326794897 -0.7853981633974483 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8798" upper="1.3090" effort="40" velocity="3.1416"/>
  </joint>
  <joint name="j7" type="revolute">
    <!-- A7: flange roll -->
    <parent link="link6"/>
    <child link="link7"/>
    <origin xyz="0 0.081 0.0607" rpy="-1.5707963267948966 3.141592653589793 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0543" upper="3.0543" effort="40" velocity="3.1416"/>
  </joint>
  <joint name="tool_point" type="fixed">
    <parent link="link7"/>
    <child link="tool"/>
    <origin xyz="0 0 0.045" rpy="0 0 0"/>
  </joint>
</robot>
