cmake_minimum_required(VERSION 3.8...3.31)
project(sh_cardio_msgs)

# The interface package of the sh_cardio node. Build it in a colcon workspace
# (`colcon build --packages-select sh_cardio_msgs`) so that rclpy / rclcpp / `ros2 topic echo`
# can decode the node's topics and call its services. The Rust node does not need it: it mirrors
# these files in src/interfaces.rs, and a test keeps the two in step.

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(std_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/BloodPressure.msg"
  "msg/NeuralActivity.msg"
  "msg/Heartbeat.msg"
  "msg/SimulationStatus.msg"
  "msg/HrvMetrics.msg"
  "msg/Cohort.msg"
  "msg/HrvSummary.msg"
  "msg/Ecg.msg"
  "srv/SetDelays.srv"
  "srv/SetNoise.srv"
  "srv/Reset.srv"
  "srv/StartRecording.srv"
  "srv/StopRecording.srv"
  "srv/ComputeHrv.srv"
  DEPENDENCIES std_msgs builtin_interfaces
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
