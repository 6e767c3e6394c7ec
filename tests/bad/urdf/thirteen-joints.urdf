<!-- expect-line: 0 -->
<!-- expect: the robot has 13 movable joints; esosmc models at most 12 -->
<robot name="long">
  <link name="l0" />
  <link name="l1"><inertial><mass value="1" /><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01" /></inertial></link>
  <link name="l2"><inertial><mass value="1" /><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01" /></inertial></link>
  <link name="l3"><inertial><mass value="1" /><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01" /></inertial></link>
  <link name="l4"><inertial><mass value="1" /><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01" /></inertial></link>
  <link name="l5"><inertial><mass value="1" /><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01" /></inertial></link>
  <link name="l6"><inertial><mass value="1" /><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01" /></inertial></link>
  <link name="l7"><inertial><mass value="1" /><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01" /></inertial></link>
  <link name="l8"><inertial><mass value="1" /><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01" /></inertial></link>
  <link name="l9"><inertial><mass value="1" /><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01" /></inertial></link>
  <link name="l10"><inertial><mass value="1" /><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01" /></inertial></link>
  <link name="l11"><inertial><mass value="1" /><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01" /></inertial></link>
  <link name="l12"><inertial><mass value="1" /><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01" /></inertial></link>
  <link name="l13"><inertial><mass value="1" /><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01" /></inertial></link>
  <joint name="j1" type="continuous"><parent link="l0" /><child link="l1" /><origin xyz="0.1 0 0" /></joint>
  <joint name="j2" type="continuous"><parent link="l1" /><child link="l2" /><origin xyz="0.1 0 0" /></joint>
  <joint name="j3" type="continuous"><parent link="l2" /><child link="l3" /><origin xyz="0.1 0 0" /></joint>
  <joint name="j4" type="continuous"><parent link="l3" /><child link="l4" /><origin xyz="0.1 0 0" /></joint>
  <joint name="j5" type="continuous"><parent link="l4" /><child link="l5" /><origin xyz="0.1 0 0" /></joint>
  <joint name="j6" type="continuous"><parent link="l5" /><child link="l6" /><origin xyz="0.1 0 0" /></joint>
  <joint name="j7" type="continuous"><parent link="l6" /><child link="l7" /><origin xyz="0.1 0 0" /></joint>
  <joint name="j8" type="continuous"><parent link="l7" /><child link="l8" /><origin xyz="0.1 0 0" /></joint>
  <joint name="j9" type="continuous"><parent link="l8" /><child link="l9" /><origin xyz="0.1 0 0" /></joint>
  <joint name="j10" type="continuous"><parent link="l9" /><child link="l10" /><origin xyz="0.1 0 0" /></joint>
  <joint name="j11" type="continuous"><parent link="l10" /><child link="l11" /><origin xyz="0.1 0 0" /></joint>
  <joint name="j12" type="continuous"><parent link="l11" /><child link="l12" /><origin xyz="0.1 0 0" /></joint>
  <joint name="j13" type="continuous"><parent link="l12" /><child link="l13" /><origin xyz="0.1 0 0" /></joint>
</robot>
