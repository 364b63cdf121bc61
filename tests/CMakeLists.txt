find_package(GTest REQUIRED)
include(GoogleTest)
# One test binary from every tests/test_*.cpp; each TEST is its own ctest case.
file(GLOB PSMC_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
add_executable(psmc_tests ${PSMC_TEST_SOURCES})
target_link_libraries(psmc_tests PRIVATE psmc::psmc GTest::gtest_main ${MUJOCO_LIBRARY} ${orocos_kdl_LIBRARIES})
target_include_directories(psmc_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${orocos_kdl_INCLUDE_DIRS})
# The no-allocation tests need Eigen's runtime malloc check in the test translation units.
target_compile_definitions(psmc_tests PRIVATE EIGEN_RUNTIME_NO_MALLOC
  PSMC_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
  PSMC_CLI="$<TARGET_FILE:psmc_cli>")
target_compile_options(psmc_tests PRIVATE ${PSMC_WARNINGS})
add_dependencies(psmc_tests psmc_cli)
gtest_discover_tests(psmc_tests WORKING_DIRECTORY ${CMAKE_SOURCE_DIR} DISCOVERY_TIMEOUT 60)
