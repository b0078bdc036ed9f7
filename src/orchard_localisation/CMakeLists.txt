cmake_minimum_required(VERSION 3.10)
project(orchard_localisation)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(catkin REQUIRED COMPONENTS diagnostic_updater geometry_msgs nav_msgs nodelet
  orchard_common orchard_drivers orchard_map orchard_msgs pluginlib roscpp roslib sensor_msgs tf2
  tf2_geometry_msgs tf2_ros visualization_msgs)
find_package(Boost REQUIRED)
find_package(Eigen3 REQUIRED)
find_package(MRPT 2.0 REQUIRED COMPONENTS bayes poses)
find_package(PCL REQUIRED COMPONENTS common sample_consensus)

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES ${PROJECT_NAME}_core ${PROJECT_NAME}_nodelets
  CATKIN_DEPENDS diagnostic_updater geometry_msgs nav_msgs nodelet orchard_common orchard_drivers
    orchard_map orchard_msgs roscpp sensor_msgs tf2_ros visualization_msgs
  DEPENDS Boost EIGEN3
)

include_directories(include SYSTEM ${catkin_INCLUDE_DIRS} ${Boost_INCLUDE_DIRS} ${EIGEN3_INCLUDE_DIRS}
  ${PCL_INCLUDE_DIRS})

# ROS-free core: constraint model and structural analysis, the EKF (MRPT's Kalman filter
# framework), hypothesis tests and fault isolation. MRPT headers stay in src/ekf.cpp.
add_library(${PROJECT_NAME}_core
  src/constraint_model.cpp
  src/ekf.cpp
  src/hypothesis_tests.cpp
  src/isolation.cpp
  src/localiser.cpp
  src/residual_generator.cpp
  src/residuals.cpp
  src/row_features.cpp
  src/signature_design.cpp
  src/structural_analysis.cpp
  src/supervisor.cpp
  src/tractor_equations.cpp
)
target_link_libraries(${PROJECT_NAME}_core ${orchard_map_LIBRARIES} ${orchard_common_LIBRARIES}
  ${MRPT_LIBRARIES} ${PCL_LIBRARIES})
# PCL (sample consensus for the row lines) stays in src/row_features.cpp.
target_compile_definitions(${PROJECT_NAME}_core PRIVATE ${PCL_DEFINITIONS})
target_compile_options(${PROJECT_NAME}_core PRIVATE -Wall -Wextra -Wpedantic -Werror)

# Thin nodelet: messages <-> the Localiser core (no maths).
add_library(${PROJECT_NAME}_nodelets nodelets/localiser_nodelet.cpp)
target_link_libraries(${PROJECT_NAME}_nodelets ${PROJECT_NAME}_core ${catkin_LIBRARIES})
add_dependencies(${PROJECT_NAME}_nodelets ${catkin_EXPORTED_TARGETS})
target_compile_options(${PROJECT_NAME}_nodelets PRIVATE -Wall -Wextra)

# scripts/structural_analysis wraps this tool (INTERFACES.md "Structural analysis tool").
add_executable(structural_analysis tools/structural_analysis.cpp)
target_link_libraries(structural_analysis ${PROJECT_NAME}_core)
target_compile_options(structural_analysis PRIVATE -Wall -Wextra)
target_compile_definitions(structural_analysis PRIVATE
  ORCHARD_DEFAULT_MODEL="${CMAKE_CURRENT_SOURCE_DIR}/config/tractor_model.yaml")

install(TARGETS ${PROJECT_NAME}_core ${PROJECT_NAME}_nodelets
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})
install(TARGETS structural_analysis RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY include/${PROJECT_NAME}/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})
install(DIRECTORY config/ DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION}/config)
install(FILES nodelet_plugins.xml DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  catkin_add_gtest(test_${PROJECT_NAME}_core
    test/test_constraint_model.cpp
    test/test_ekf.cpp
    test/test_hypothesis_tests.cpp
    test/test_isolation.cpp
    test/test_row_features.cpp
    test/test_structural_analysis.cpp
    test/test_supervisor.cpp
    test/test_fix_quality_pairing.cpp
    WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(test_${PROJECT_NAME}_core ${PROJECT_NAME}_core GTest::gtest_main)
  target_compile_definitions(test_${PROJECT_NAME}_core PRIVATE
    ORCHARD_REPO_DIR="${CMAKE_CURRENT_SOURCE_DIR}/../.."
    ORCHARD_CONFIG_DIR="${CMAKE_CURRENT_SOURCE_DIR}/config")
  # The localiser and its residual generators (config/residuals.yaml).
  catkin_add_gtest(test_${PROJECT_NAME}_localiser
    test/test_localiser.cpp
    test/test_residual_generator.cpp
    test/test_residuals.cpp
    WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(test_${PROJECT_NAME}_localiser ${PROJECT_NAME}_core GTest::gtest_main)
  target_compile_definitions(test_${PROJECT_NAME}_localiser PRIVATE
    ORCHARD_REPO_DIR="${CMAKE_CURRENT_SOURCE_DIR}/../.."
    ORCHARD_CONFIG_DIR="${CMAKE_CURRENT_SOURCE_DIR}/config")
  # The command-line tool's JSON (INTERFACES.md "Structural analysis tool"), pytest.
  catkin_run_tests_target("pytest" "structural_analysis_tool" "pytest-structural_analysis_tool.xml"
    COMMAND "/usr/bin/env STRUCTURAL_ANALYSIS=$<TARGET_FILE:structural_analysis> /usr/bin/python3 -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/test/test_structural_analysis_tool.py --junitxml=${CATKIN_TEST_RESULTS_DIR}/${PROJECT_NAME}/pytest-structural_analysis_tool.xml"
    DEPENDENCIES structural_analysis)
  find_package(rostest REQUIRED)
  # Bag replay of a generated faulted run (GPS step, gyro bias) through the nodelets.
  add_rostest(test/localisation_replay.test DEPENDENCIES ${PROJECT_NAME}_nodelets)
  # The same with a GPS ramp and an encoder scale fault (faults a Mahalanobis gate misses).
  add_rostest(test/localisation_slow_faults_replay.test DEPENDENCIES ${PROJECT_NAME}_nodelets)
endif()
