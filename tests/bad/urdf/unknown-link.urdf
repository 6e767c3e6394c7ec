<!-- expect-line: 12 -->
<!-- expect: joint `j1`: its child link `hand` is not in the file -->
<robot name="bad">
  <link name="base" />
  <link name="arm">
    <inertial>
      <origin xyz="0.2 0 0" />
      <mass value="1.0" />
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01" />
    </inertial>
  </link>
  <joint name="j1" type="continuous">
    <parent link="base" />
    <child link="hand" />
  </joint>
</robot>
