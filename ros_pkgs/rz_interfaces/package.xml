<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>rz_interfaces</name>
  <version>0.1.0</version>
  <description>Messages of the rz suite that no standard message holds: every wheel's normal reaction with its 1-sigma and state, every wheel's margins and limits, and every wheel's peak friction, at one stamp for the whole vehicle.</description>
  <maintainer email="maintainers@rz.invalid">rz maintainers</maintainer>
  <license>Apache-2.0</license>

  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>

  <depend>std_msgs</depend>

  <exec_depend>rosidl_default_runtime</exec_depend>

  <member_of_group>rosidl_interface_packages</member_of_group>

  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
