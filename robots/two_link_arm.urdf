<?xml version="1.0"?>
<!-- The paper's two-link arm (the built-in `two-link-arm` plant, TwoLinkArm::paper) as a
     URDF: a vertical x-z plane under gravity (0, 0, -9.81); both joints rotate about -y so a
     positive angle lifts the link; q1 is measured from the horizontal, q2 relative to link 1.
     m = (2, 1.5) kg, L = (0.5, 0.4) m, uniform rods: centre of mass at L/2, I = m L^2/12. -->
<robot name="two_link_arm">
  <link name="base" />
  <joint name="q1" type="continuous">
    <parent link="base" />
    <child link="link1" />
    <origin xyz="0 0 0" rpy="0 0 0" />
    <axis xyz="0 -1 0" />
  </joint>
  <link name="link1">
    <inertial>
      <origin xyz="0.25 0 0" rpy="0 0 0" />
      <mass value="2.0" />
      <inertia ixx="0.041666666666666664" ixy="0" ixz="0" iyy="0.041666666666666664" iyz="0" izz="0.041666666666666664" />
    </inertial>
  </link>
  <joint name="q2" type="continuous">
    <parent link="link1" />
    <child link="link2" />
    <origin xyz="0.5 0 0" rpy="0 0 0" />
    <axis xyz="0 -1 0" />
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0.2 0 0" rpy="0 0 0" />
      <mass value="1.5" />
      <inertia ixx="0.020000000000000004" ixy="0" ixz="0" iyy="0.020000000000000004" iyz="0" izz="0.020000000000000004" />
    </inertial>
  </link>
</robot>
