<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>rz_bringup</name>
  <version>0.1.0</version>
  <description>The rz command: model demo, graph runner, launch and parameter files.</description>
  <maintainer email="maintainers@rz.invalid">rz maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rz_model</exec_depend>
  <exec_depend>python3-yaml</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
