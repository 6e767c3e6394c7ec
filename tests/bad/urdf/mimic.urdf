<!-- expect-line: 18 -->
<!-- expect: joint `j2`: a mimic joint (of `j1`) is refused -->
<robot name="bad">
  <link name="base" />
  <link name="arm">
    <inertial>
      <origin xyz="0.2 0 0" />
      <mass value="1.0" />
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01" />
    </inertial>
  </link>
  <joint name="j1" type="revolute">
    <parent link="base" />
    <child link="arm" />
    <axis xyz="0 0 1" />
    <limit lower="-1" upper="1" effort="10" velocity="1" />
  </joint>
  <joint name="j2" type="prismatic">
    <parent link="arm" />
    <child link="tip" />
    <axis xyz="1 0 0" />
    <limit lower="0" upper="0.1" effort="10" velocity="1" />
    <mimic joint="j1" multiplier="1" />
  </joint>
  <link name="tip">
    <inertial>
      <mass value="0.1" />
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001" />
    </inertial>
  </link>
</robot>
