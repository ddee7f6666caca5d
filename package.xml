<?xml version="1.0" encoding="UTF-8" standalone="no" ?>
<package format="1" xmlns="https://wiki.freecad.org/Package_Metadata">
  <name>PolarFill</name>
  <description>Fill n-sided holes with NURBS surfaces that meet their neighbours smoothly: polar G2 caps (Shi et al. 2013) and rational Coons patches with epsilon-G1 continuity and positive weights (Yang 2006).</description>
  <version>0.1.0</version>
  <date>2026-12-13</date>
  <maintainer email="polarfill@example.org">PolarFill developers</maintainer>
  <license file="LICENSE">LGPL-2.1-or-later</license>
  <url type="repository" branch="main">https://github.com/example-org/PolarFill</url>
  <url type="bugtracker">https://github.com/example-org/PolarFill/issues</url>
  <url type="readme">https://github.com/example-org/PolarFill/blob/main/README.md</url>
  <icon>resources/icons/PolarFill.svg</icon>
  <tag>surface</tag>
  <tag>NURBS</tag>
  <tag>hole filling</tag>
  <tag>vertex blend</tag>
  <depend>numpy</depend>
  <depend>scipy</depend>
  <content>
    <workbench>
      <name>PolarFill</name>
      <classname>PolarFillWorkbench</classname>
      <description>Fill n-sided holes with G2 polar caps or rational Coons patches.</description>
      <icon>resources/icons/PolarFill.svg</icon>
      <subdirectory>./</subdirectory>
      <freecadmin>0.20</freecadmin>
      <depend>numpy</depend>
      <depend>scipy</depend>
    </workbench>
  </content>
</package>
