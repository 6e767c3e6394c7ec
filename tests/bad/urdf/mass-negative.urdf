<!-- expect-line: 5 -->
<!-- expect: link `arm`: mass = -1 must be finite and not negative -->
<robot name="bad">
  <link name="base" />
  <link name="arm">
    <inertial>
      <mass value="-1" />
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01" />
    </inertial>
  </link>
  <joint name="j1" type="continuous">
    <parent link="base" />
    <child link="arm" />
  </joint>
</robot>
