cmake_minimum_required(VERSION 3.16)
project(ersfd_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(action_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/ProbeBlock.msg"
  "msg/BearingForces.msg"
  "msg/RigState.msg"
  "msg/SpeedSetpoint.msg"
  "msg/ProbeCurve.msg"
  "msg/CriticalSpeed.msg"
  "msg/TheoryCurve.msg"
  "msg/AmplitudeFrequencyCurve.msg"
  "msg/AmplitudeFrequencyCurveUpdate.msg"
  "msg/FaultEvent.msg"
  "srv/InjectFault.srv"
  "msg/ConsumerProgress.msg"
  "action/RunUp.action"
  DEPENDENCIES std_msgs builtin_interfaces action_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
