cmake_minimum_required(VERSION 3.10)
project(orchard_semantic)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(catkin REQUIRED COMPONENTS diagnostic_updater nav_msgs nodelet orchard_common
  orchard_map orchard_msgs pluginlib rosbag roscpp roslib sensor_msgs tf2 tf2_eigen tf2_msgs
  tf2_ros visualization_msgs)
find_package(Eigen3 REQUIRED)
find_package(PCL REQUIRED COMPONENTS common sample_consensus)
find_package(octomap REQUIRED)

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES ${PROJECT_NAME}_core ${PROJECT_NAME}_nodelets
  CATKIN_DEPENDS diagnostic_updater nav_msgs nodelet orchard_common orchard_map orchard_msgs
    roscpp sensor_msgs tf2_ros visualization_msgs
  DEPENDS EIGEN3 OCTOMAP
)

include_directories(include SYSTEM ${catkin_INCLUDE_DIRS} ${EIGEN3_INCLUDE_DIRS}
  ${PCL_INCLUDE_DIRS} ${OCTOMAP_INCLUDE_DIRS})

# ROS-free core. PCL stays in src/indicators.cpp, OctoMap in src/obstacle_grid.cpp.
add_library(${PROJECT_NAME}_core
  src/automaton.cpp
  src/dataset.cpp
  src/indicators.cpp
  src/obstacle_grid.cpp
  src/quantiser.cpp
  src/semantic_supervisor.cpp
  src/trainer.cpp
)
target_link_libraries(${PROJECT_NAME}_core ${orchard_map_LIBRARIES} ${orchard_common_LIBRARIES}
  ${PCL_LIBRARIES} ${OCTOMAP_LIBRARIES})
target_compile_definitions(${PROJECT_NAME}_core PRIVATE ${PCL_DEFINITIONS})
target_compile_options(${PROJECT_NAME}_core PRIVATE -Wall -Wextra -Wpedantic -Werror)

# Thin nodelets: the semantic observer + supervisor, and the obstacle grid.
add_library(${PROJECT_NAME}_nodelets nodelets/obstacle_grid_nodelet.cpp nodelets/semantic_nodelet.cpp)
target_link_libraries(${PROJECT_NAME}_nodelets ${PROJECT_NAME}_core ${catkin_LIBRARIES})
add_dependencies(${PROJECT_NAME}_nodelets ${catkin_EXPORTED_TARGETS})
target_compile_options(${PROJECT_NAME}_nodelets PRIVATE -Wall -Wextra)

# ROS-free tools: training and evaluation of the semantic model (scripts/train_semantic).
add_executable(evaluate_semantic tools/evaluate_semantic.cpp)
target_link_libraries(evaluate_semantic ${PROJECT_NAME}_core)
target_compile_options(evaluate_semantic PRIVATE -Wall -Wextra -Wpedantic -Werror)
add_executable(train_semantic tools/train_semantic.cpp)
target_link_libraries(train_semantic ${PROJECT_NAME}_core)
target_compile_options(train_semantic PRIVATE -Wall -Wextra -Wpedantic -Werror)

install(TARGETS ${PROJECT_NAME}_core ${PROJECT_NAME}_nodelets
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})
# ROS side: samples from a recorded bag (rosbag C++ API).
add_executable(extract_indicators tools/extract_indicators.cpp)
add_dependencies(extract_indicators ${catkin_EXPORTED_TARGETS})
target_link_libraries(extract_indicators ${PROJECT_NAME}_core ${catkin_LIBRARIES})
target_compile_options(extract_indicators PRIVATE -Wall -Wextra -Werror)
target_compile_definitions(extract_indicators PRIVATE
  ORCHARD_REPO_DIR="${CMAKE_CURRENT_SOURCE_DIR}/../..")

install(TARGETS evaluate_semantic extract_indicators train_semantic
  RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY include/${PROJECT_NAME}/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})
install(DIRECTORY config/ DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION}/config)
install(FILES nodelet_plugins.xml DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  catkin_add_gtest(test_${PROJECT_NAME}_core
    test/test_automaton.cpp
    test/test_dataset.cpp
    test/test_indicators.cpp
    test/test_obstacle_grid.cpp
    test/test_quantiser.cpp
    test/test_semantic_supervisor.cpp
    test/test_trainer.cpp
    WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(test_${PROJECT_NAME}_core ${PROJECT_NAME}_core GTest::gtest_main)
  target_compile_definitions(test_${PROJECT_NAME}_core PRIVATE
    ORCHARD_REPO_DIR="${CMAKE_CURRENT_SOURCE_DIR}/../.."
    ORCHARD_SHARED_DATA="${CMAKE_CURRENT_SOURCE_DIR}/../../../shared/data"
    ORCHARD_CONFIG_DIR="${CMAKE_CURRENT_SOURCE_DIR}/config")
  # The training and evaluation tools on small CSVs, pytest.
  catkin_run_tests_target("pytest" "semantic_tools" "pytest-semantic_tools.xml"
    COMMAND "/usr/bin/env TRAIN_SEMANTIC=$<TARGET_FILE:train_semantic> EVALUATE_SEMANTIC=$<TARGET_FILE:evaluate_semantic> /usr/bin/python3 -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/test/test_semantic_tools.py --junitxml=${CATKIN_TEST_RESULTS_DIR}/${PROJECT_NAME}/pytest-semantic_tools.xml"
    DEPENDENCIES evaluate_semantic train_semantic)
  find_package(rostest REQUIRED)
  # Bag replay through the localisation and the semantic level (accuracy, fields, grid).
  add_rostest(test/semantic_replay.test DEPENDENCIES ${PROJECT_NAME}_nodelets)
endif()
