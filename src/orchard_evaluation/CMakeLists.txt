cmake_minimum_required(VERSION 3.10)
project(orchard_evaluation)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(catkin REQUIRED COMPONENTS orchard_common orchard_localisation orchard_map orchard_mission
  orchard_semantic orchard_sim)
find_package(Eigen3 REQUIRED)

catkin_package(CATKIN_DEPENDS orchard_common orchard_localisation orchard_map orchard_mission
  orchard_semantic orchard_sim
  DEPENDS EIGEN3)

include_directories(SYSTEM ${catkin_INCLUDE_DIRS} ${EIGEN3_INCLUDE_DIRS})

# Localisation benchmark (scripts/benchmark): simulator core -> localiser core in-process.
add_executable(evaluate_localisation tools/evaluate_localisation.cpp)
target_link_libraries(evaluate_localisation ${catkin_LIBRARIES})
target_compile_options(evaluate_localisation PRIVATE -Wall -Wextra -Werror)
target_compile_definitions(evaluate_localisation PRIVATE
  ORCHARD_REPO_DIR="${CMAKE_CURRENT_SOURCE_DIR}/../..")

# Samples of the semantic observer from a simulated run (scripts/train_semantic, benchmark).
add_executable(semantic_dataset tools/semantic_dataset.cpp)
target_link_libraries(semantic_dataset ${catkin_LIBRARIES})
target_compile_options(semantic_dataset PRIVATE -Wall -Wextra -Werror)
target_compile_definitions(semantic_dataset PRIVATE ORCHARD_REPO_DIR="${CMAKE_CURRENT_SOURCE_DIR}/../..")

# The semantic supervision against a wrong a-priori map (scripts/benchmark, map-error tests).
add_executable(semantic_map_check tools/semantic_map_check.cpp)
target_link_libraries(semantic_map_check ${catkin_LIBRARIES})
target_compile_options(semantic_map_check PRIVATE -Wall -Wextra -Werror)
target_compile_definitions(semantic_map_check PRIVATE ORCHARD_REPO_DIR="${CMAKE_CURRENT_SOURCE_DIR}/../..")

# Scenario validation and resolution of the stack's map and mission (scripts/demo).
add_executable(check_scenario tools/check_scenario.cpp)
target_link_libraries(check_scenario ${catkin_LIBRARIES})
target_compile_options(check_scenario PRIVATE -Wall -Wextra -Werror)
target_compile_definitions(check_scenario PRIVATE ORCHARD_REPO_DIR="${CMAKE_CURRENT_SOURCE_DIR}/../..")

install(TARGETS check_scenario evaluate_localisation semantic_dataset semantic_map_check RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  # The localiser on generated orchards (other layouts) and the demo's scenario check, pytest.
  catkin_run_tests_target("pytest" "generalisation" "pytest-generalisation.xml"
    COMMAND "/usr/bin/env EVALUATE_LOCALISATION=$<TARGET_FILE:evaluate_localisation> CHECK_SCENARIO=$<TARGET_FILE:check_scenario> /usr/bin/python3 -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/test/test_generalisation.py --junitxml=${CATKIN_TEST_RESULTS_DIR}/${PROJECT_NAME}/pytest-generalisation.xml"
    DEPENDENCIES evaluate_localisation check_scenario)
  # The semantic supervisor against a wrong a-priori map, pytest.
  catkin_run_tests_target("pytest" "semantic_map_errors" "pytest-semantic_map_errors.xml"
    COMMAND "/usr/bin/env SEMANTIC_MAP_CHECK=$<TARGET_FILE:semantic_map_check> /usr/bin/python3 -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/test/test_semantic_map_errors.py --junitxml=${CATKIN_TEST_RESULTS_DIR}/${PROJECT_NAME}/pytest-semantic_map_errors.xml"
    DEPENDENCIES semantic_map_check)
endif()
