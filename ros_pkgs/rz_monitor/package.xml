<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>rz_monitor</name>
  <version>0.1.0</version>
  <description>The monitor node: R_z against the live bearing-capacity, traction and steering limits, with margin alarms on /diagnostics; and the vehicle's load-balance check over the four corners' R_z.</description>
  <maintainer email="maintainers@rz.invalid">rz maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rz_model</exec_depend>
  <exec_depend>rz_cdr</exec_depend>
  <exec_depend>rz_ros</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>rz_interfaces</exec_depend>
  <exec_depend>python3-numpy</exec_depend>

  <test_depend>diagnostic_msgs</test_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>rcl_interfaces</test_depend>
  <test_depend>rosgraph_msgs</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
