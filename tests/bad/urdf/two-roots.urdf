<!-- expect-line: 0 -->
<!-- expect: the file has 2 root links (links no joint has as child): a tree has one: base, arm -->
<robot name="bad">
  <link name="base" />
  <link name="arm">
    <inertial>
      <origin xyz="0.2 0 0" />
      <mass value="1.0" />
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01" />
    </inertial>
  </link>
  <link name="loose" />
  <joint name="j1" type="continuous">
    <parent link="base" />
    <child link="loose" />
  </joint>
</robot>
