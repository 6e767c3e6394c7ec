<!-- expect-line: 6 -->
<!-- expect: joint `j1` moves no mass -->
<robot name="bad">
  <link name="base" />
  <link name="arm" />
  <joint name="j1" type="prismatic">
    <parent link="base" />
    <child link="arm" />
    <axis xyz="1 0 0" />
    <limit lower="0" upper="1" effort="10" velocity="1" />
  </joint>
</robot>
