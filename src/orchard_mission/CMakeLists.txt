cmake_minimum_required(VERSION 3.10)
project(orchard_mission)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(catkin REQUIRED COMPONENTS diagnostic_updater geometry_msgs nav_msgs nodelet
  orchard_common orchard_map orchard_msgs pluginlib roscpp roslib sensor_msgs std_msgs tf2
  tf2_geometry_msgs topic_tools visualization_msgs)
find_package(Eigen3 REQUIRED)
find_package(ompl REQUIRED)

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES ${PROJECT_NAME}_core ${PROJECT_NAME}_nodelets
  CATKIN_DEPENDS diagnostic_updater geometry_msgs nav_msgs nodelet orchard_common orchard_map
    orchard_msgs roscpp sensor_msgs std_msgs topic_tools visualization_msgs
  DEPENDS EIGEN3 OMPL
)

include_directories(include SYSTEM ${catkin_INCLUDE_DIRS} ${EIGEN3_INCLUDE_DIRS} ${OMPL_INCLUDE_DIRS})

# ROS-free core. OMPL stays in src/planner.cpp.
add_library(${PROJECT_NAME}_core
  src/mission.cpp
  src/mission_automaton.cpp
  src/mission_supervisor.cpp
  src/moving_obstacles.cpp
  src/obstacle_cells.cpp
  src/passing.cpp
  src/path.cpp
  src/planner.cpp
  src/rules.cpp
  src/self_start.cpp
  src/stall.cpp
  src/tool_gate.cpp
  src/tracker.cpp
  src/watchdog.cpp
)
target_link_libraries(${PROJECT_NAME}_core ${orchard_map_LIBRARIES} ${orchard_common_LIBRARIES}
  ${OMPL_LIBRARIES})
target_compile_options(${PROJECT_NAME}_core PRIVATE -Wall -Wextra -Wpedantic -Werror)

# Thin nodelets: the mission supervisor (planner, rules, tracker, tool gate) and its watchdog.
add_library(${PROJECT_NAME}_nodelets nodelets/mission_nodelet.cpp nodelets/watchdog_nodelet.cpp)
target_link_libraries(${PROJECT_NAME}_nodelets ${PROJECT_NAME}_core ${catkin_LIBRARIES})
add_dependencies(${PROJECT_NAME}_nodelets ${catkin_EXPORTED_TARGETS})
target_compile_options(${PROJECT_NAME}_nodelets PRIVATE -Wall -Wextra)

# Planning-time benchmark (scripts/benchmark), ROS-free.
add_executable(bench_planner tools/bench_planner.cpp)
target_link_libraries(bench_planner ${PROJECT_NAME}_core)
target_compile_options(bench_planner PRIVATE -Wall -Wextra -Wpedantic -Werror)

install(TARGETS bench_planner ${PROJECT_NAME}_core ${PROJECT_NAME}_nodelets
  RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION}
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})
install(DIRECTORY include/${PROJECT_NAME}/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})
install(DIRECTORY config/ DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION}/config)
install(FILES nodelet_plugins.xml DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  catkin_add_gtest(test_${PROJECT_NAME}_core
    test/test_mission.cpp
    test/test_mission_automaton.cpp
    test/test_mission_supervisor.cpp
    test/test_moving_obstacles.cpp
    test/test_passing.cpp
    test/test_planner.cpp
    test/test_rules.cpp
    test/test_self_start.cpp
    test/test_stall.cpp
    test/test_tool_gate.cpp
    test/test_tracker.cpp
    test/test_watchdog.cpp
    WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(test_${PROJECT_NAME}_core ${PROJECT_NAME}_core GTest::gtest_main)
  target_compile_definitions(test_${PROJECT_NAME}_core PRIVATE
    ORCHARD_REPO_DIR="${CMAKE_CURRENT_SOURCE_DIR}/../.."
    ORCHARD_CONFIG_DIR="${CMAKE_CURRENT_SOURCE_DIR}/config")
  find_package(rostest REQUIRED)
  # Closed-loop missions of the whole stack in the simulated orchard (check_mission_run.py).
  add_rostest(test/mission_dense_obstacle.test DEPENDENCIES ${PROJECT_NAME}_nodelets)
  add_rostest(test/mission_headland_person.test DEPENDENCIES ${PROJECT_NAME}_nodelets)
  add_rostest(test/mission_headland_crossing.test DEPENDENCIES ${PROJECT_NAME}_nodelets)
  add_rostest(test/mission_kill.test DEPENDENCIES ${PROJECT_NAME}_nodelets)
  add_rostest(test/localiser_kill.test DEPENDENCIES ${PROJECT_NAME}_nodelets)
  add_rostest(test/localiser_hang.test DEPENDENCIES ${PROJECT_NAME}_nodelets)
  add_rostest(test/mission_self_start.test DEPENDENCIES ${PROJECT_NAME}_nodelets)
  add_rostest(test/mission_stall.test DEPENDENCIES ${PROJECT_NAME}_nodelets)
  add_rostest(test/mission_next_task.test DEPENDENCIES ${PROJECT_NAME}_nodelets)
  add_rostest(test/mission_passing.test DEPENDENCIES ${PROJECT_NAME}_nodelets)
  add_rostest(test/mission_unplannable_turn.test DEPENDENCIES ${PROJECT_NAME}_nodelets)
  add_rostest(test/mission_under_load.test DEPENDENCIES ${PROJECT_NAME}_nodelets)
  add_rostest(test/mission_map_error.test DEPENDENCIES ${PROJECT_NAME}_nodelets)
  add_rostest(test/mission_cherry_cleared.test DEPENDENCIES ${PROJECT_NAME}_nodelets)
  add_rostest(test/mission_map_error_replay.test DEPENDENCIES ${PROJECT_NAME}_nodelets)
endif()
