<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>jumper_sim_node</name>
  <version>0.1.0</version>
  <description>Structure simulator of the bistable jumper: pseudo-rigid 1-DOF model and nonlinear beam model on sim time.</description>
  <maintainer email="maintainers@jumper.invalid">jumper maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>jumper_description</exec_depend>
  <exec_depend>jumper_actuation</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
