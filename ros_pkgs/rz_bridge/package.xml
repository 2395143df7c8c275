<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>rz_bridge</name>
  <version>0.1.0</version>
  <description>The live graph over the Foxglove WebSocket protocol: every topic's raw CDR with its
    ros2msg schema, on loopback by default, and a Foxglove layout of the corners.</description>
  <maintainer email="maintainers@rz.invalid">rz maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rz_bag</exec_depend>
  <exec_depend>rz_ros</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <!-- no rosdep key in rosdistro: rosdep's pip convention python3-<pip name>-pip -->
  <exec_depend>python3-foxglove-sdk-pip</exec_depend>

  <test_depend>diagnostic_msgs</test_depend>
  <test_depend>python3-psutil</test_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-rosbags-pip</test_depend>
  <test_depend>rosgraph_msgs</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
