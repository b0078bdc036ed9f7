cmake_minimum_required(VERSION 3.10)
project(orchard_sim)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(catkin REQUIRED COMPONENTS orchard_common orchard_map)
find_package(Eigen3 REQUIRED)
find_package(ompl REQUIRED)      # Dubins headland turns of the default route
find_package(yaml-cpp REQUIRED)  # re-emitting an inline mission of a scenario

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES ${PROJECT_NAME}_core
  CATKIN_DEPENDS orchard_common orchard_map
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
  src/stereo.cpp
  src/tractor.cpp
  src/world.cpp
)
target_link_libraries(${PROJECT_NAME}_core ${orchard_map_LIBRARIES} ${orchard_common_LIBRARIES}
  ${OMPL_LIBRARIES} yaml-cpp)
target_compile_options(${PROJECT_NAME}_core PRIVATE -Wall -Wextra -Wpedantic -Werror)

install(TARGETS ${PROJECT_NAME}_core
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})
install(DIRECTORY include/${PROJECT_NAME}/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  catkin_add_gtest(test_${PROJECT_NAME}_core
    test/test_gps.cpp
    test/test_laser.cpp
    test/test_odometry.cpp
    test/test_route.cpp
    test/test_scenario.cpp
    test/test_stereo.cpp
    test/test_tractor.cpp
    test/test_world.cpp
    WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(test_${PROJECT_NAME}_core ${PROJECT_NAME}_core gtest_main)
  target_compile_definitions(test_${PROJECT_NAME}_core PRIVATE
    ORCHARD_REPO_DIR="${CMAKE_CURRENT_SOURCE_DIR}/../..")
endif()
