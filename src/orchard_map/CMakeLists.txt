cmake_minimum_required(VERSION 3.10)
project(orchard_map)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(catkin REQUIRED COMPONENTS diagnostic_updater geometry_msgs nodelet orchard_common
  pluginlib roscpp sensor_msgs visualization_msgs)
find_package(Eigen3 REQUIRED)
list(APPEND CMAKE_MODULE_PATH /usr/share/cmake/geographiclib)
find_package(GeographicLib REQUIRED)

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES ${PROJECT_NAME}_core ${PROJECT_NAME}_nodelets
  CATKIN_DEPENDS geometry_msgs nodelet orchard_common roscpp sensor_msgs visualization_msgs
  DEPENDS EIGEN3 GeographicLib
)

include_directories(include SYSTEM ${catkin_INCLUDE_DIRS} ${EIGEN3_INCLUDE_DIRS}
  ${GeographicLib_INCLUDE_DIRS})

# ROS-free core: map model, validation, queries, geodesy (GeographicLib). Links no ROS.
add_library(${PROJECT_NAME}_core src/coverage.cpp src/geodesy.cpp src/geofence.cpp
  src/orchard_map.cpp)
target_link_libraries(${PROJECT_NAME}_core ${orchard_common_LIBRARIES} ${GeographicLib_LIBRARIES})
target_compile_options(${PROJECT_NAME}_core PRIVATE -Wall -Wextra -Wpedantic -Werror)

# Thin nodelet: latched rviz markers and the datum.
add_library(${PROJECT_NAME}_nodelets nodelets/fix_to_map.cpp nodelets/map_publisher.cpp)
target_link_libraries(${PROJECT_NAME}_nodelets ${PROJECT_NAME}_core ${catkin_LIBRARIES})
target_compile_options(${PROJECT_NAME}_nodelets PRIVATE -Wall -Wextra)

install(TARGETS ${PROJECT_NAME}_core ${PROJECT_NAME}_nodelets
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})
install(DIRECTORY include/${PROJECT_NAME}/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})
install(FILES nodelet_plugins.xml DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  find_package(rostest REQUIRED)
  catkin_add_gtest(test_${PROJECT_NAME} test/test_coverage.cpp test/test_geodesy.cpp
    test/test_geofence.cpp test/test_map.cpp
    WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(test_${PROJECT_NAME} ${PROJECT_NAME}_core GTest::gtest_main)
  target_compile_definitions(test_${PROJECT_NAME} PRIVATE
    ORCHARD_MAPS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/../../maps")
  add_rostest(test/map_markers.test DEPENDENCIES ${PROJECT_NAME}_nodelets)
  add_rostest(test/rviz_screenshot.test DEPENDENCIES ${PROJECT_NAME}_nodelets)
endif()
