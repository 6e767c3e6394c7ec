<!-- expect-line: 12 -->
<!-- expect: joint `free`: type `floating` is refused -->
<robot name="bad">
  <link name="base" />
  <link name="arm">
    <inertial>
      <origin xyz="0.2 0 0" />
      <mass value="1.0" />
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01" />
    </inertial>
  </link>
  <joint name="free" type="floating">
    <parent link="base" />
    <child link="arm" />
  </joint>
</robot>
