<!-- expect-line: 0 -->
<!-- expect: not a URDF robot description -->
<robot name="broken">
  <link name="base">
</robot>
