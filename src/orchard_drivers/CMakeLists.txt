cmake_minimum_required(VERSION 3.10)
project(orchard_drivers)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(catkin REQUIRED)

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES ${PROJECT_NAME}_core
)

include_directories(include SYSTEM ${catkin_INCLUDE_DIRS})

# ROS-free core: SICK LMS-200 telegram codec and NMEA 0183 parser/writer. Links no ROS.
add_library(${PROJECT_NAME}_core src/lms200_emulator.cpp src/lms200_protocol.cpp src/nmea.cpp
  src/serial_port.cpp)
target_compile_options(${PROJECT_NAME}_core PRIVATE -Wall -Wextra -Wpedantic -Werror)

install(TARGETS ${PROJECT_NAME}_core
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})
install(DIRECTORY include/${PROJECT_NAME}/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  catkin_add_gtest(test_lms200_protocol test/test_lms200_protocol.cpp)
  target_link_libraries(test_lms200_protocol ${PROJECT_NAME}_core GTest::gtest_main)
  catkin_add_gtest(test_nmea test/test_nmea.cpp)
  target_link_libraries(test_nmea ${PROJECT_NAME}_core GTest::gtest_main)
  catkin_add_gtest(test_lms200_emulator test/test_lms200_emulator.cpp)
  target_link_libraries(test_lms200_emulator ${PROJECT_NAME}_core GTest::gtest_main)
  catkin_add_gtest(test_serial_port test/test_serial_port.cpp)
  target_link_libraries(test_serial_port ${PROJECT_NAME}_core GTest::gtest_main)
  # Real receiver logs, read in place (never copied into the repository).
  target_compile_definitions(test_nmea PRIVATE
    ORCHARD_SHARED_DATA="${CMAKE_CURRENT_SOURCE_DIR}/../../../shared/data")
endif()
