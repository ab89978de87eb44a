<?xml version="1.0"?>
<!--
  FANUC LR Mate 200iD/7L, written for hrc from the arm's public numbers (FANUC data sheet /
  ROS-Industrial kinematics): joint origins, axes, position limits and velocity limits.
  Collision geometry: seven capsules (one per moving or base link) fitted by hand to the arm's
  envelope; no meshes, no visuals. Units: m, rad, rad/s.
    J1 origin z 0.330, axis  z, +-170 deg,   370 deg/s
    J2 origin x 0.050, axis  y, -100/+145,   310 deg/s
    J3 origin z 0.440, axis -y, -70/+213,    410 deg/s
    J4 origin z 0.035, axis -x, +-190,       550 deg/s
    J5 origin x 0.420, axis -y, +-125,       545 deg/s
    J6 origin x 0.080, axis -x, +-360,      1000 deg/s
  A URDF <capsule> is along its local z; `length` is the length of its cylindrical part.
-->
<robot name="lrmate200id7l">
  <link name="base_link">
    <!-- pedestal and J1 housing: z 0 .. 0.33 -->
    <collision name="base">
      <origin xyz="0 0 0.165" rpy="0 0 0"/>
      <geometry><capsule radius="0.09" length="0.15"/></geometry>
    </collision>
  </link>
  <link name="link_1">
    <!-- shoulder housing around the J2 axis (along y) -->
    <collision name="shoulder">
      <origin xyz="0.05 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><capsule radius="0.085" length="0.10"/></geometry>
    </collision>
  </link>
  <link name="link_2">
    <!-- upper arm J2 -> J3 along z -->
    <collision name="upper_arm">
      <origin xyz="0 0 0.22" rpy="0 0 0"/>
      <geometry><capsule radius="0.065" length="0.32"/></geometry>
    </collision>
  </link>
  <link name="link_3">
    <!-- elbow housing around the J3 axis (along y) -->
    <collision name="elbow">
      <origin xyz="0 0 0.02" rpy="1.5707963267948966 0 0"/>
      <geometry><capsule radius="0.07" length="0.08"/></geometry>
    </collision>
  </link>
  <link name="link_4">
    <!-- forearm J4 -> J5 along x -->
    <collision name="forearm">
      <origin xyz="0.20 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><capsule radius="0.055" length="0.30"/></geometry>
    </collision>
  </link>
  <link name="link_5">
    <!-- wrist around the J5 axis (along y) -->
    <collision name="wrist">
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><capsule radius="0.045" length="0.06"/></geometry>
    </collision>
  </link>
  <link name="link_6">
    <!-- flange and a short tool along x -->
    <collision name="tool">
      <origin xyz="0.04 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><capsule radius="0.04" length="0.08"/></geometry>
    </collision>
  </link>
  <link name="flange"/>
  <link name="tool0"/>

  <joint name="joint_1" type="revolute">
    <origin xyz="0 0 0.330" rpy="0 0 0"/>
    <parent link="base_link"/>
    <child link="link_1"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="0" velocity="6.457718232379019"/>
  </joint>
  <joint name="joint_2" type="revolute">
    <origin xyz="0.050 0 0" rpy="0 0 0"/>
    <parent link="link_1"/>
    <child link="link_2"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.7453292519943295" upper="2.530727415391778" effort="0" velocity="5.410520681182422"/>
  </joint>
  <joint name="joint_3" type="revolute">
    <origin xyz="0 0 0.440" rpy="0 0 0"/>
    <parent link="link_2"/>
    <child link="link_3"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.2217304763960306" upper="3.717551306747922" effort="0" velocity="7.155849933176751"/>
  </joint>
  <joint name="joint_4" type="revolute">
    <origin xyz="0 0 0.035" rpy="0 0 0"/>
    <parent link="link_3"/>
    <child link="link_4"/>
    <axis xyz="-1 0 0"/>
    <limit lower="-3.3161255787892263" upper="3.3161255787892263" effort="0" velocity="9.599310885968812"/>
  </joint>
  <joint name="joint_5" type="revolute">
    <origin xyz="0.420 0 0" rpy="0 0 0"/>
    <parent link="link_4"/>
    <child link="link_5"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.181661564992912" upper="2.181661564992912" effort="0" velocity="9.512044423369096"/>
  </joint>
  <joint name="joint_6" type="revolute">
    <origin xyz="0.080 0 0" rpy="0 0 0"/>
    <parent link="link_5"/>
    <child link="link_6"/>
    <axis xyz="-1 0 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="0" velocity="17.453292519943297"/>
  </joint>
  <joint name="link_6-flange" type="fixed">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <parent link="link_6"/>
    <child link="flange"/>
  </joint>
  <joint name="flange-tool0" type="fixed">
    <origin xyz="0 0 0" rpy="3.141592653589793 -1.5707963267948966 0"/>
    <parent link="flange"/>
    <child link="tool0"/>
  </joint>
</robot>
