cmake_minimum_required(VERSION 3.10)
project(orchard_sim)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(catkin REQUIRED COMPONENTS diagnostic_updater geometry_msgs nav_msgs nodelet
  orchard_common orchard_drivers orchard_map orchard_msgs pluginlib rosbag roscpp rosgraph_msgs sensor_msgs std_msgs tf2
  tf2_msgs tf2_ros visualization_msgs)
find_package(Eigen3 REQUIRED)
find_package(ompl REQUIRED)      # Dubins headland turns of the default route
find_package(yaml-cpp REQUIRED)  # re-emitting an inline mission of a scenario

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES ${PROJECT_NAME}_core ${PROJECT_NAME}_nodelets
  CATKIN_DEPENDS geometry_msgs nav_msgs nodelet orchard_common orchard_drivers orchard_map
    orchard_msgs roscpp
    rosgraph_msgs sensor_msgs std_msgs tf2_msgs visualization_msgs
  DEPENDS EIGEN3
)

include_directories(include SYSTEM ${catkin_INCLUDE_DIRS} ${EIGEN3_INCLUDE_DIRS} ${OMPL_INCLUDE_DIRS})

# ROS-free core: scenario, world and ray casting, tractor, sensor models, faults, route.
add_library(${PROJECT_NAME}_core
  src/faults.cpp
  src/gps.cpp
  src/laser.cpp
  src/odometry.cpp
  src/route.cpp
  src/scenario.cpp
  src/serial_emulation.cpp
  src/simulation.cpp
  src/stereo.cpp
  src/tractor.cpp
  src/world.cpp
)
target_link_libraries(${PROJECT_NAME}_core ${orchard_drivers_LIBRARIES} ${orchard_map_LIBRARIES}
  ${orchard_common_LIBRARIES}
  ${OMPL_LIBRARIES} yaml-cpp)
target_compile_options(${PROJECT_NAME}_core PRIVATE -Wall -Wextra -Wpedantic -Werror)

# ROS side: message conversion shared by the nodelet and the bag writer.
add_library(${PROJECT_NAME}_ros nodelets/ros_conversions.cpp nodelets/sim_io.cpp)
add_dependencies(${PROJECT_NAME}_ros ${catkin_EXPORTED_TARGETS})
target_link_libraries(${PROJECT_NAME}_ros ${PROJECT_NAME}_core ${catkin_LIBRARIES})
target_compile_options(${PROJECT_NAME}_ros PRIVATE -Wall -Wextra)

add_library(${PROJECT_NAME}_nodelets nodelets/simulator_nodelet.cpp)
target_link_libraries(${PROJECT_NAME}_nodelets ${PROJECT_NAME}_ros ${catkin_LIBRARIES})
target_compile_options(${PROJECT_NAME}_nodelets PRIVATE -Wall -Wextra)

add_executable(simulate_to_bag nodelets/simulate_to_bag.cpp)
target_link_libraries(simulate_to_bag ${PROJECT_NAME}_ros ${catkin_LIBRARIES})
target_compile_options(simulate_to_bag PRIVATE -Wall -Wextra)

install(TARGETS ${PROJECT_NAME}_core ${PROJECT_NAME}_nodelets ${PROJECT_NAME}_ros
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})
install(TARGETS simulate_to_bag RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY include/${PROJECT_NAME}/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})
install(FILES nodelet_plugins.xml DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  catkin_add_gtest(test_${PROJECT_NAME}_core
    test/test_gps.cpp
    test/test_laser.cpp
    test/test_odometry.cpp
    test/test_route.cpp
    test/test_scenario.cpp
    test/test_serial_emulation.cpp
    test/test_stereo.cpp
    test/test_tractor.cpp
    test/test_world.cpp
    WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(test_${PROJECT_NAME}_core ${PROJECT_NAME}_core GTest::gtest_main)
  target_compile_definitions(test_${PROJECT_NAME}_core PRIVATE
    ORCHARD_REPO_DIR="${CMAKE_CURRENT_SOURCE_DIR}/../..")
  # The bag the simulator writes, read back with rosbag (pytest).
  catkin_run_tests_target("pytest" "simulate_bag" "pytest-simulate_bag.xml"
    COMMAND "/usr/bin/env SIMULATE_TO_BAG=$<TARGET_FILE:simulate_to_bag> /usr/bin/python3 -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/test/test_simulate_bag.py --junitxml=${CATKIN_TEST_RESULTS_DIR}/${PROJECT_NAME}/pytest-simulate_bag.xml"
    DEPENDENCIES simulate_to_bag)
  find_package(rostest REQUIRED)
  add_rostest(test/sim_nodelet.test DEPENDENCIES ${PROJECT_NAME}_nodelets)
  add_rostest(test/rviz_sim.test DEPENDENCIES ${PROJECT_NAME}_nodelets)
  add_rostest(test/sim_serial_drivers.test DEPENDENCIES ${PROJECT_NAME}_nodelets)
endif()
