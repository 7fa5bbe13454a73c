<?xml version="1.0"?>
<!-- Lets Drake resolve package://iropro_drake/models/... URLs to this checkout. -->
<package format="2">
  <name>iropro_drake</name>
  <version>0.1.0</version>
  <description>Models and scenes of iropro-drake.</description>
  <maintainer email="dev@iropro-drake.invalid">iropro-drake developers</maintainer>
  <license>BSD-3-Clause</license>
</package>
