cmake_minimum_required(VERSION 3.10)
project(orchard_drivers)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(catkin REQUIRED COMPONENTS cv_bridge diagnostic_updater geometry_msgs image_geometry
  message_filters nav_msgs nodelet orchard_common orchard_msgs pluginlib rosbag roscpp sensor_msgs tf2 tf2_ros)
find_package(Eigen3 REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS calib3d core imgcodecs imgproc)
find_package(yaml-cpp REQUIRED)
list(APPEND CMAKE_MODULE_PATH /usr/share/cmake/geographiclib)
find_package(GeographicLib REQUIRED)  # calibrate_odometry: lat/lon -> local metric frame

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES ${PROJECT_NAME}_core ${PROJECT_NAME}_nodelets
  CATKIN_DEPENDS cv_bridge geometry_msgs nav_msgs nodelet orchard_common orchard_msgs roscpp sensor_msgs
  DEPENDS EIGEN3 OpenCV
)

include_directories(include SYSTEM ${catkin_INCLUDE_DIRS} ${EIGEN3_INCLUDE_DIRS}
  ${OpenCV_INCLUDE_DIRS})

# ROS-free core: LMS-200 protocol, emulator and driver logic; NMEA and the fix it gives;
# serial lines; the odometry model and its calibration; the stereo matcher (OpenCV).
add_library(${PROJECT_NAME}_core
  src/gnss_fix.cpp
  src/lms200_driver.cpp
  src/lms200_emulator.cpp
  src/lms200_protocol.cpp
  src/nmea.cpp
  src/odometry_calibration.cpp
  src/odometry_model.cpp
  src/serial_port.cpp
  src/stereo_matcher.cpp
)
target_link_libraries(${PROJECT_NAME}_core ${OpenCV_LIBS} yaml-cpp ${orchard_common_LIBRARIES})
target_compile_options(${PROJECT_NAME}_core PRIVATE -Wall -Wextra -Wpedantic -Werror)

# Thin nodelets.
add_library(${PROJECT_NAME}_nodelets
  nodelets/gnss_nodelet.cpp
  nodelets/lms200_nodelet.cpp
  nodelets/odometry_nodelet.cpp
  nodelets/stereo_nodelet.cpp
)
add_dependencies(${PROJECT_NAME}_nodelets ${catkin_EXPORTED_TARGETS})
target_link_libraries(${PROJECT_NAME}_nodelets ${PROJECT_NAME}_core ${catkin_LIBRARIES})
target_compile_options(${PROJECT_NAME}_nodelets PRIVATE -Wall -Wextra)

# Odometry calibration from a bag with RTK-GPS.
add_executable(calibrate_odometry tools/calibrate_odometry.cpp)
add_dependencies(calibrate_odometry ${catkin_EXPORTED_TARGETS})
target_include_directories(calibrate_odometry SYSTEM PRIVATE ${GeographicLib_INCLUDE_DIRS})
target_link_libraries(calibrate_odometry ${PROJECT_NAME}_core ${catkin_LIBRARIES}
  ${GeographicLib_LIBRARIES})
target_compile_options(calibrate_odometry PRIVATE -Wall -Wextra)

# A SICK LMS-200 on a pseudo-terminal (bench tests of the driver without hardware).
add_executable(lms200_emulator_pty tools/lms200_emulator_pty.cpp)
target_link_libraries(lms200_emulator_pty ${PROJECT_NAME}_core)
target_compile_options(lms200_emulator_pty PRIVATE -Wall -Wextra)

# Throughput of the cores (scripts/benchmark).
add_executable(bench_drivers tools/bench_drivers.cpp)
target_link_libraries(bench_drivers ${PROJECT_NAME}_core ${OpenCV_LIBS})
target_compile_options(bench_drivers PRIVATE -Wall -Wextra)

install(TARGETS ${PROJECT_NAME}_core ${PROJECT_NAME}_nodelets
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})
install(TARGETS bench_drivers calibrate_odometry lms200_emulator_pty RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY include/${PROJECT_NAME}/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})
install(FILES nodelet_plugins.xml DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  find_package(rostest REQUIRED)
  # Real sensor logs and images, read in place from ../shared/data (never copied here).
  set(SHARED_DATA "${CMAKE_CURRENT_SOURCE_DIR}/../../../shared/data")
  catkin_add_gtest(test_${PROJECT_NAME}_core
    test/test_fuzz_regressions.cpp
    test/test_gnss_fix.cpp
    test/test_lms200_driver.cpp
    test/test_lms200_emulator.cpp
    test/test_lms200_protocol.cpp
    test/test_nmea.cpp
    test/test_odometry_calibration.cpp
    test/test_odometry_model.cpp
    test/test_serial_port.cpp
    test/test_stereo_matcher.cpp
    WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(test_${PROJECT_NAME}_core ${PROJECT_NAME}_core GTest::gtest_main)
  target_compile_definitions(test_${PROJECT_NAME}_core PRIVATE
    ORCHARD_SHARED_DATA="${SHARED_DATA}"
    ORCHARD_REPO_DIR="${CMAKE_CURRENT_SOURCE_DIR}/../..")
  add_rostest(test/stereo_nodelet.test DEPENDENCIES ${PROJECT_NAME}_nodelets)
  # Odometry calibration end to end: a simulator bag (orchard_sim's simulate_to_bag, built in
  # the same workspace) through calibrate_odometry (pytest).
  catkin_run_tests_target("pytest" "calibrate_odometry_bag" "pytest-calibrate_odometry_bag.xml"
    COMMAND "/usr/bin/env CALIBRATE_ODOMETRY=$<TARGET_FILE:calibrate_odometry> /usr/bin/python3 -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/test/test_calibrate_odometry_bag.py --junitxml=${CATKIN_TEST_RESULTS_DIR}/${PROJECT_NAME}/pytest-calibrate_odometry_bag.xml"
    DEPENDENCIES calibrate_odometry)
  add_rostest(test/odometry_nodelet.test DEPENDENCIES ${PROJECT_NAME}_nodelets)
  add_rostest(test/gnss_real_logs.test DEPENDENCIES ${PROJECT_NAME}_nodelets)
  add_rostest(test/lms200_pty.test DEPENDENCIES ${PROJECT_NAME}_nodelets lms200_emulator_pty)
  add_rostest(test/tractor_launch.test DEPENDENCIES ${PROJECT_NAME}_nodelets lms200_emulator_pty)
endif()
