<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>sim_publisher</name>
  <version>0.1.0</version>
  <description>The simulated vehicle corner: publishes the suspension travel (the paper's virtual sensor)
    and the ground truth, paced to the wall clock or faster with /clock.</description>
  <maintainer email="maintainers@rz.invalid">rz maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rz_model</exec_depend>
  <exec_depend>rz_cdr</exec_depend>
  <exec_depend>rz_ros</exec_depend>
  <exec_depend>rz_interfaces</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>

  <test_depend>diagnostic_msgs</test_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
