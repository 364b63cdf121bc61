cmake_minimum_required(VERSION 3.22)
project(psmc VERSION 0.1.0 LANGUAGES C CXX Fortran)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(PSMC_BUILD_TESTS "Build the unit tests" ON)
option(PSMC_BUILD_BENCH "Build the benchmarks" ON)
option(PSMC_WERROR "Treat warnings in our own code as errors" ON)
option(PSMC_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(PSMC_CHECKED "Build the library itself checked (asserts on, EIGEN_RUNTIME_NO_MALLOC) and test it directly" OFF)
option(PSMC_FUZZ "Build the libFuzzer harnesses in fuzz/ (needs clang)" OFF)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(urdfdom REQUIRED)
# ${MUJOCO_LIBRARY} from libmujoco-dev names a missing qhull include dir: link the library directly.
find_library(MUJOCO_LIBRARY NAMES mujoco REQUIRED)
find_package(orocos_kdl REQUIRED)
find_package(LAPACK REQUIRED)
find_library(SLICOT_LIBRARY NAMES slicot REQUIRED)
find_library(TINYXML_LIBRARY NAMES tinyxml REQUIRED)  # urdfdom's XML parser (its headers include tinyxml.h)

# Warnings for our own targets only.
set(PSMC_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion)
# GCC 12 reports false -Wuse-after-free / -Wrestrict inside Eigen's and libstdc++'s headers;
# real use-after-free is caught by the AddressSanitizer build instead.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  list(APPEND PSMC_WARNINGS -Wno-use-after-free -Wno-restrict)
endif()
if(PSMC_WERROR)
  list(APPEND PSMC_WARNINGS -Werror)
endif()
if(PSMC_SANITIZE)
  # ASan + UBSan, the first report aborts. UBSan's object-size and pointer-overflow checks are
  # left to ASan, which catches the out-of-bounds access itself: on Eigen's small functions
  # these two cost ~40% of the sanitized run time (docs/hardening.md).
  set(PSMC_SANITIZE_FLAGS -fsanitize=address,undefined -fno-sanitize=object-size,pointer-overflow
      -fno-sanitize-recover=all)
  add_compile_options(${PSMC_SANITIZE_FLAGS} -fno-omit-frame-pointer)
  add_link_options(${PSMC_SANITIZE_FLAGS})
endif()
if(PSMC_FUZZ)
  # Coverage instrumentation for libFuzzer only where the harnesses steer: the readers, model
  # validation and what a parsed file feeds at set-up (LQ design, reference tables). The
  # numeric code (dynamics, controllers' update, simulation) is left out: its coverage counters
  # on top of UBSan's checks made the sanitizer test suite ~2.5x slower. The harnesses add
  # the libFuzzer main at link time (fuzz/CMakeLists.txt).
  file(GLOB PSMC_FUZZ_COVERED CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/io/*.cpp
       ${CMAKE_CURRENT_SOURCE_DIR}/src/control/lq_design.cpp
       ${CMAKE_CURRENT_SOURCE_DIR}/src/sim/reference.cpp)
  set_source_files_properties(${PSMC_FUZZ_COVERED} PROPERTIES COMPILE_OPTIONS -fsanitize=fuzzer-no-link)
endif()

# The library: every source under src/ (one file per area topic; the layout mirrors include/psmc/).
file(GLOB_RECURSE PSMC_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(psmc ${PSMC_SOURCES})
add_library(psmc::psmc ALIAS psmc)
target_include_directories(psmc PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_include_directories(psmc SYSTEM PRIVATE ${urdfdom_INCLUDE_DIRS})
target_link_libraries(psmc
  PUBLIC Eigen3::Eigen yaml-cpp
  PRIVATE ${urdfdom_LIBRARIES} ${TINYXML_LIBRARY} ${MUJOCO_LIBRARY} ${SLICOT_LIBRARY} ${LAPACK_LIBRARIES} gfortran)
target_compile_options(psmc PRIVATE ${PSMC_WARNINGS})
if(PSMC_CHECKED)
  target_compile_definitions(psmc PUBLIC EIGEN_RUNTIME_NO_MALLOC)
  target_compile_options(psmc PRIVATE -UNDEBUG -O1)
endif()
include(GNUInstallDirs)
target_compile_definitions(psmc
  PUBLIC $<BUILD_INTERFACE:PSMC_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}">
  PRIVATE PSMC_INSTALL_DATADIR="${CMAKE_INSTALL_FULL_DATADIR}/psmc")
set_target_properties(psmc PROPERTIES POSITION_INDEPENDENT_CODE ON)

# The command line tool: build/psmc
file(GLOB PSMC_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/apps/*.cpp)
add_executable(psmc_cli ${PSMC_APP_SOURCES})
set_target_properties(psmc_cli PROPERTIES OUTPUT_NAME psmc RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
target_link_libraries(psmc_cli PRIVATE psmc::psmc CLI11::CLI11)
target_compile_options(psmc_cli PRIVATE ${PSMC_WARNINGS})
# `psmc --version` prints the project version
target_compile_definitions(psmc_cli PRIVATE PSMC_VERSION="${PROJECT_VERSION}")

if(PSMC_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(PSMC_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(PSMC_FUZZ)
  add_subdirectory(fuzz)
endif()
if(PSMC_SANITIZE AND PSMC_BUILD_TESTS)
  # the sanitizer build (CI) parses GoogleTest, Eigen and yaml-cpp once for all test sources
  target_precompile_headers(psmc_tests PRIVATE <gtest/gtest.h> <Eigen/Core> <Eigen/Eigenvalues> <Eigen/Geometry>
                            <yaml-cpp/yaml.h> <filesystem> <fstream> <random> <sstream> <string> <vector>)
endif()

# Installation: find_package(psmc) → psmc::psmc
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
install(TARGETS psmc EXPORT psmcTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(TARGETS psmc_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/psmc DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY models scenarios tools DESTINATION ${CMAKE_INSTALL_DATADIR}/psmc)
install(EXPORT psmcTargets NAMESPACE psmc:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/psmc)
configure_package_config_file(cmake/psmcConfig.cmake.in ${CMAKE_BINARY_DIR}/psmcConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/psmc)
write_basic_package_version_file(${CMAKE_BINARY_DIR}/psmcConfigVersion.cmake COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_BINARY_DIR}/psmcConfig.cmake ${CMAKE_BINARY_DIR}/psmcConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/psmc)
