<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>rz_bringup</name>
  <version>0.1.0</version>
  <description>The rz command: model demo, graph runner, launch and parameter files.</description>
  <maintainer email="maintainers@rz.invalid">rz maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rz_model</exec_depend>
  <exec_depend>rz_bag</exec_depend>
  <exec_depend>rz_bridge</exec_depend>
  <exec_depend>rz_observer</exec_depend>
  <exec_depend>rz_monitor</exec_depend>
  <exec_depend>sim_publisher</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>rz_ros</exec_depend>
  <exec_depend>rz_cdr</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <!-- no rosdep key in rosdistro: rosdep's pip convention python3-<pip name>-pip -->
  <exec_depend>python3-distributed-pip</exec_depend>

  <test_depend>rz_interfaces</test_depend>
  <test_depend>rosgraph_msgs</test_depend>
  <test_depend>sensor_msgs</test_depend>
  <test_depend>geometry_msgs</test_depend>
  <test_depend>python3-psutil</test_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-rosbags-pip</test_depend>
  <test_depend>python3-selenium</test_depend>
  <!-- no rosdep key in rosdistro: rosdep's pip convention python3-<pip name>-pip -->
  <test_depend>python3-mcap-pip</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
