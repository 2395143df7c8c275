<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>rz_cdr</name>
  <version>0.1.0</version>
  <description>Plain CDR (XCDR1, little-endian) encoding and decoding of the graph's fixed-layout messages
    (JointState, WrenchStamped, Vector3Stamped), in pure Python struct code: no rclpy, no message packages,
    so the nodes and the offline bag reader share one codec.</description>
  <maintainer email="maintainers@rz.invalid">rz maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>python3-numpy</exec_depend>
  <test_depend>geometry_msgs</test_depend>
  <test_depend>rclpy</test_depend>
  <test_depend>sensor_msgs</test_depend>
  <test_depend>python3-hypothesis</test_depend>
  <test_depend>rz_interfaces</test_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-rosbags-pip</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
