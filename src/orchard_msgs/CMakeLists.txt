cmake_minimum_required(VERSION 3.10)
project(orchard_msgs)

find_package(catkin REQUIRED COMPONENTS message_generation std_msgs)

add_message_files(FILES
  ActiveFaults.msg
  DriveCommand.msg
  GnssStatus.msg
  LocalisationSupervisorState.msg
  MissionState.msg
  Residuals.msg
  SemanticIndicators.msg
  SemanticState.msg
  SprayerState.msg
  SteeringAngle.msg
  ToolCommand.msg
  WheelTicks.msg
)
generate_messages(DEPENDENCIES std_msgs)

catkin_package(CATKIN_DEPENDS message_runtime std_msgs)
