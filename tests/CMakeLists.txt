find_package(GTest REQUIRED)
include(GoogleTest)

# The tests run against a checked build of the library: the same sources (all three layers,
# psmc_core, psmc_io and psmc_sim, in one static library) compiled with
# assertions on (no NDEBUG) and EIGEN_RUNTIME_NO_MALLOC, so that
# Eigen::internal::set_is_malloc_allowed(false) really aborts on a heap allocation made
# anywhere in our code (in a Release build Eigen's check is compiled out).
set(PSMC_CHECKED_FLAGS -UNDEBUG -O1)
if(PSMC_CHECKED)
  # the library is already checked (sanitizer/fuzz builds): test it directly
  add_library(psmc_checked ALIAS psmc)
else()
  add_library(psmc_checked STATIC ${PSMC_SOURCES})
  psmc_lane_flags()  # the kernels' instruction sets (CMakeLists.txt)
  target_include_directories(psmc_checked PUBLIC ${CMAKE_SOURCE_DIR}/include)
  target_include_directories(psmc_checked SYSTEM PRIVATE ${urdfdom_INCLUDE_DIRS})
  target_link_libraries(psmc_checked
    PUBLIC Eigen3::Eigen yaml-cpp
    PRIVATE ${urdfdom_LIBRARIES} ${TINYXML_LIBRARY} ${MUJOCO_LIBRARY} ${SLICOT_LIBRARY} ${LAPACK_LIBRARIES} gfortran
            Boost::headers TBB::tbb ${CMAKE_DL_LIBS})
  target_compile_definitions(psmc_checked PUBLIC EIGEN_RUNTIME_NO_MALLOC)
  target_compile_options(psmc_checked PRIVATE ${PSMC_WARNINGS} ${PSMC_CHECKED_FLAGS})
endif()

# One test binary from every tests/test_*.cpp; each TEST is its own ctest case.
file(GLOB PSMC_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
# support/allocation_counter.cpp replaces malloc and free in this binary (not under a sanitizer)
add_executable(psmc_tests ${PSMC_TEST_SOURCES} ${CMAKE_CURRENT_SOURCE_DIR}/support/allocation_counter.cpp)
target_link_libraries(psmc_tests PRIVATE psmc_checked GTest::gtest_main GTest::gmock ${MUJOCO_LIBRARY} ${orocos_kdl_LIBRARIES})
target_include_directories(psmc_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${orocos_kdl_INCLUDE_DIRS})
# PSMC_SOURCE_DIR: the tests read the source tree's models/, scenarios/ and docs/ (the library
# itself finds its data from its own location, src/io/paths.cpp)
target_compile_definitions(psmc_tests PRIVATE
  PSMC_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  PSMC_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
  PSMC_CLI="$<TARGET_FILE:psmc_cli>"
  PSMC_VERSION="${PROJECT_VERSION}")
target_compile_options(psmc_tests PRIVATE ${PSMC_WARNINGS} ${PSMC_CHECKED_FLAGS})
add_dependencies(psmc_tests psmc_cli)
gtest_discover_tests(psmc_tests WORKING_DIRECTORY ${CMAKE_SOURCE_DIR} DISCOVERY_TIMEOUT 120 TEST_FILTER "-PaperEndToEnd.*")
# `psmc paper` runs once (a ctest fixture) for the four PaperEndToEnd tests, not once per test
set(PSMC_PAPER_E2E_DIR ${CMAKE_BINARY_DIR}/paper-e2e)
add_test(NAME PaperEndToEnd.RunOnce COMMAND ${CMAKE_COMMAND} -DCLI=$<TARGET_FILE:psmc_cli> -DDIR=${PSMC_PAPER_E2E_DIR}
         -P ${CMAKE_CURRENT_SOURCE_DIR}/run_paper_once.cmake WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
set_tests_properties(PaperEndToEnd.RunOnce PROPERTIES FIXTURES_SETUP paper_e2e)
gtest_discover_tests(psmc_tests WORKING_DIRECTORY ${CMAKE_SOURCE_DIR} DISCOVERY_TIMEOUT 120 TEST_FILTER "PaperEndToEnd.*"
                     PROPERTIES FIXTURES_REQUIRED paper_e2e ENVIRONMENT PSMC_PAPER_E2E_DIR=${PSMC_PAPER_E2E_DIR})

# The include rules of the layers (tools/check_includes.py, docs/layout.md), and a fixture with
# forbidden includes on which the check must fail (so that it can).
add_test(NAME include_rules COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/tools/check_includes.py ${CMAKE_SOURCE_DIR})
add_test(NAME include_rules_fixture COMMAND /bin/sh ${CMAKE_CURRENT_SOURCE_DIR}/include_rules_fixture/check.sh
         /usr/bin/python3 ${CMAKE_SOURCE_DIR}/tools/check_includes.py)

# The shipped studies (docs/studies.md), their runs shortened: `psmc sweep` end to end on 2 threads.
add_test(NAME study_lambda_sweep COMMAND /bin/sh ${CMAKE_CURRENT_SOURCE_DIR}/run_shipped_study.sh $<TARGET_FILE:psmc_cli>
         studies/lambda_sweep.yaml ${CMAKE_BINARY_DIR}/studies/lambda_sweep 10 0.5 WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
add_test(NAME study_robustness_step COMMAND /bin/sh ${CMAKE_CURRENT_SOURCE_DIR}/run_shipped_study.sh $<TARGET_FILE:psmc_cli>
         studies/robustness_step.yaml ${CMAKE_BINARY_DIR}/studies/robustness_step 800 0.3 WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
add_test(NAME study_robustness_wall COMMAND /bin/sh ${CMAKE_CURRENT_SOURCE_DIR}/run_shipped_study.sh $<TARGET_FILE:psmc_cli>
         studies/robustness_wall.yaml ${CMAKE_BINARY_DIR}/studies/robustness_wall 800 0.3 WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
# the λ × K_D map, 1.5 s runs, and property (v) of docs/psmc.md checked on its cells
add_test(NAME study_lambda_kd_map COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_lambda_kd_map.py
         $<TARGET_FILE:psmc_cli> studies/lambda_kd_map.yaml ${CMAKE_BINARY_DIR}/studies/lambda_kd_map
         WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})

# The relocatable install (tests/install_test.sh): install, move the prefix, build examples/
# against it, run the example and the installed CLI. Not in the sanitizer and fuzz builds, whose
# instrumented static libraries need the sanitizer runtime in the consumer.
if(NOT PSMC_SANITIZE AND NOT PSMC_FUZZ)
  add_test(NAME install COMMAND /bin/sh ${CMAKE_CURRENT_SOURCE_DIR}/install_test.sh ${CMAKE_BINARY_DIR}
           ${CMAKE_SOURCE_DIR} ${CMAKE_COMMAND})
  set_tests_properties(install PROPERTIES TIMEOUT 300)
endif()

# psmc render (docs/render.md): its own small binary, so that the GL-free psmc_tests need not link
# the render target; the renders run through the CLI (llvmpipe on the CPU, 160x120 frames)
add_executable(psmc_render_tests ${CMAKE_CURRENT_SOURCE_DIR}/render/test_render.cpp)
target_link_libraries(psmc_render_tests PRIVATE psmc_render GTest::gtest_main)
target_include_directories(psmc_render_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(psmc_render_tests PRIVATE PSMC_SOURCE_DIR="${CMAKE_SOURCE_DIR}" PSMC_CLI="$<TARGET_FILE:psmc_cli>")
target_compile_options(psmc_render_tests PRIVATE ${PSMC_WARNINGS})
add_dependencies(psmc_render_tests psmc_cli)
gtest_discover_tests(psmc_render_tests WORKING_DIRECTORY ${CMAKE_SOURCE_DIR} DISCOVERY_TIMEOUT 120 TEST_FILTER "-RenderPaper.Videos*")
gtest_discover_tests(psmc_render_tests WORKING_DIRECTORY ${CMAKE_SOURCE_DIR} DISCOVERY_TIMEOUT 120 TEST_FILTER "RenderPaper.Videos*"
                     PROPERTIES FIXTURES_REQUIRED paper_e2e ENVIRONMENT PSMC_PAPER_E2E_DIR=${PSMC_PAPER_E2E_DIR})

# The gain design on 200 random chains (tests/design/, docs/gain_design.md): against the Release
# libraries (the checked -O1 build would take an hour), one ctest case per chain. Not in the
# sanitizer build, whose instrumented design takes too long for CI.
if(NOT PSMC_SANITIZE AND NOT PSMC_FUZZ)
  add_executable(psmc_design_tests ${CMAKE_CURRENT_SOURCE_DIR}/design/test_random_chains.cpp)
  target_link_libraries(psmc_design_tests PRIVATE psmc GTest::gtest_main)
  target_include_directories(psmc_design_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_options(psmc_design_tests PRIVATE ${PSMC_WARNINGS})
  gtest_discover_tests(psmc_design_tests WORKING_DIRECTORY ${CMAKE_SOURCE_DIR} DISCOVERY_TIMEOUT 120)
endif()
