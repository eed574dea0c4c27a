<?xml version="1.0"?>
<!--
  ODIN (Omni-Directional Intelligent Navigator, University of Hawaii) with the
  planar two-link arm and load of the region-reaching paper.

  Frames: body frame forward-starboard-down (FRD); joint axes along body y,
  so the arm moves in the vehicle's x-z (pitch) plane; zero joint angle =
  link along body x; a positive angle raises the link (towards -z).
  The free-flyer root joint is added by uvms_pin.load, not in this file.
  Every value and its source: urdf/README.md.
-->
<robot name="odin_arm">
  <!-- frames of this file: forward-starboard-down bodies (uvms-pin native); ROS files are FLU -->
  <uvms_pin frame_convention="frd"/>
  <material name="hull_yellow"><color rgba="0.95 0.75 0.10 1.0"/></material>
  <material name="arm_grey"><color rgba="0.55 0.57 0.60 1.0"/></material>
  <material name="load_red"><color rgba="0.80 0.15 0.12 1.0"/></material>

  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <mass value="125.0"/>
      <inertia ixx="4.805" ixy="0" ixz="0" iyy="4.805" iyz="0" izz="4.805"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.31"/></geometry>
      <material name="hull_yellow"/>
    </visual>
  </link>

  <joint name="arm_joint_1" type="revolute">
    <parent link="base_link"/>
    <child link="arm_link_1"/>
    <origin xyz="0.20 0 0.20" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.14159" upper="3.14159" effort="20" velocity="2"/>
  </joint>

  <link name="arm_link_1">
    <inertial>
      <origin xyz="0.175 0 0" rpy="0 0 0"/>
      <mass value="0.50"/>
      <inertia ixx="1.0e-4" ixy="0" ixz="0" iyy="5.154167e-3" iyz="0" izz="5.154167e-3"/>
    </inertial>
    <visual>
      <origin xyz="0.175 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.35"/></geometry>
      <material name="arm_grey"/>
    </visual>
  </link>

  <joint name="arm_joint_2" type="revolute">
    <parent link="arm_link_1"/>
    <child link="arm_link_2"/>
    <origin xyz="0.35 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.14159" upper="3.14159" effort="20" velocity="2"/>
  </joint>

  <link name="arm_link_2">
    <inertial>
      <origin xyz="0.15 0 0" rpy="0 0 0"/>
      <mass value="0.45"/>
      <inertia ixx="9.0e-5" ixy="0" ixz="0" iyy="3.42e-3" iyz="0" izz="3.42e-3"/>
    </inertial>
    <visual>
      <origin xyz="0.15 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.30"/></geometry>
      <material name="arm_grey"/>
    </visual>
  </link>

  <joint name="load_joint" type="fixed">
    <parent link="arm_link_2"/>
    <child link="load"/>
    <origin xyz="0.30 0 0" rpy="0 0 0"/>
  </joint>

  <link name="load">
    <inertial>
      <origin xyz="0.025 0 0" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="5.625e-6" ixy="0" ixz="0" iyy="1.322917e-5" iyz="0" izz="1.322917e-5"/>
    </inertial>
    <visual>
      <origin xyz="0.025 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.015" length="0.05"/></geometry>
      <material name="load_red"/>
    </visual>
  </link>

  <joint name="end_effector_joint" type="fixed">
    <parent link="load"/>
    <child link="end_effector"/>
    <origin xyz="0.05 0 0" rpy="0 0 0"/>
  </joint>

  <link name="end_effector"/>

  <!-- Hydrodynamics in UUV Simulator's block. Fossen's signs: damping <= 0. -->
  <gazebo>
    <plugin name="uuv_plugin" filename="libuuv_underwater_object_ros_plugin.so">
      <fluid_density>1000.0</fluid_density>

      <link name="base_link">
        <volume>0.12479</volume>
        <center_of_buoyancy>0 0 0</center_of_buoyancy>
        <neutrally_buoyant>0</neutrally_buoyant>
        <hydrodynamic_model>
          <type>fossen</type>
          <added_mass>
            62.39 0 0 0 0 0
            0 62.39 0 0 0 0
            0 0 62.39 0 0 0
            0 0 0 0 0 0
            0 0 0 0 0 0
            0 0 0 0 0 0
          </added_mass>
          <linear_damping>-20 -20 -20 -5 -5 -5</linear_damping>
          <quadratic_damping>-75.48 -75.48 -75.48 -1 -1 -1</quadratic_damping>
        </hydrodynamic_model>
      </link>

      <link name="arm_link_1">
        <center_of_buoyancy>0.175 0 0</center_of_buoyancy>
        <neutrally_buoyant>0</neutrally_buoyant>
        <hydrodynamic_model>
          <type>cylinder</type>
          <radius>0.02</radius>
          <length>0.35</length>
          <axis>i</axis>
          <linear_damping>0 -0.5 -0.5 -0.01 -0.01 -0.01</linear_damping>
        </hydrodynamic_model>
      </link>

      <link name="arm_link_2">
        <center_of_buoyancy>0.15 0 0</center_of_buoyancy>
        <neutrally_buoyant>0</neutrally_buoyant>
        <hydrodynamic_model>
          <type>cylinder</type>
          <radius>0.02</radius>
          <length>0.30</length>
          <axis>i</axis>
          <linear_damping>0 -0.5 -0.5 -0.01 -0.01 -0.01</linear_damping>
        </hydrodynamic_model>
      </link>

      <link name="load">
        <center_of_buoyancy>0.025 0 0</center_of_buoyancy>
        <neutrally_buoyant>0</neutrally_buoyant>
        <hydrodynamic_model>
          <type>cylinder</type>
          <radius>0.015</radius>
          <length>0.05</length>
          <axis>i</axis>
          <linear_damping>0 -0.5 -0.5 -0.01 -0.01 -0.01</linear_damping>
        </hydrodynamic_model>
      </link>
    </plugin>
  </gazebo>
</robot>
