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
option(PSMC_PYTHON "Build the Python package psmc (pybind11, for /usr/bin/python3; docs/python.md)" ON)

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
find_package(TBB REQUIRED)  # oneTBB (libtbb-dev): the threads of `psmc sweep` (src/experiments/study.cpp)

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
  file(GLOB PSMC_FUZZ_COVERED CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/io/*.cpp)
  foreach(f scenario_file interaction_file interaction_report report sim_output)
    list(APPEND PSMC_FUZZ_COVERED ${CMAKE_CURRENT_SOURCE_DIR}/src/experiments/${f}.cpp)
  endforeach()
  list(APPEND PSMC_FUZZ_COVERED ${CMAKE_CURRENT_SOURCE_DIR}/src/sim/reference.cpp)
  list(APPEND PSMC_FUZZ_COVERED ${CMAKE_CURRENT_SOURCE_DIR}/src/control/lq_design.cpp ${CMAKE_CURRENT_SOURCE_DIR}/src/math/care.cpp)
  set_source_files_properties(${PSMC_FUZZ_COVERED} PROPERTIES COMPILE_OPTIONS -fsanitize=fuzzer-no-link)
endif()

# The libraries, one per layer (docs/layout.md; the include rules are checked by
# tools/check_includes.py): psmc_core (model, dynamics, control) <- psmc_io (file formats of the
# robot and the controller) <- psmc_sim (simulation, plants, gain design, scenarios, reports);
# psmc links all three. Shared by default: the installed libraries find their data in
# <prefix>/share/psmc from their own location (src/io/paths.cpp). The sanitizer and fuzz builds
# stay static, as before the split.
if(PSMC_SANITIZE OR PSMC_FUZZ)
  set(PSMC_SHARED_DEFAULT OFF)
else()
  set(PSMC_SHARED_DEFAULT ON)
endif()
option(PSMC_SHARED "Build psmc_core, psmc_io and psmc_sim as shared libraries" ${PSMC_SHARED_DEFAULT})
if(PSMC_SHARED)
  set(PSMC_LIBRARY_TYPE SHARED)
else()
  set(PSMC_LIBRARY_TYPE STATIC)
endif()
find_package(Boost 1.74 REQUIRED)  # header-only Odeint, used in src/sim/integrators.cpp only
include(GNUInstallDirs)
file(GLOB_RECURSE PSMC_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/model/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/src/math/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/src/dynamics/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/src/control/*.cpp)
file(GLOB_RECURSE PSMC_IO_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/io/*.cpp)
# the simulation target: the loop and the plants (sim/, sim/mujoco/), the analysis of runs and loops
# (analysis/) and the experiments with their files and reports (experiments/)
file(GLOB_RECURSE PSMC_SIM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/sim/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/src/analysis/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/src/experiments/*.cpp)
# The batch kernels in SIMD lanes (src/sim/lanes/, docs/simulator.md "Batches in SIMD lanes"): one
# source per instruction set, chosen at run time by CPU dispatch, so the build stays portable.
# No FMA contraction, so a lane rounds as the scalar path does. Source properties are per
# directory: every directory that compiles these files calls this (the checked test library
# builds PSMC_SOURCES in tests/).
function(psmc_lane_flags)
  set(dir ${PROJECT_SOURCE_DIR}/src/sim/lanes)
  # (GCC cannot see that the scratch arrays of k entries are written before they are read)
  set(common -ffp-contract=off $<$<CXX_COMPILER_ID:GNU>:-Wno-psabi> $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)
  set_source_files_properties(${dir}/lanes_avx512.cpp PROPERTIES COMPILE_OPTIONS "-march=x86-64-v4;${common}")
  set_source_files_properties(${dir}/lanes_avx2.cpp PROPERTIES COMPILE_OPTIONS "-march=x86-64-v3;${common}")
  set_source_files_properties(${dir}/lanes_sse2.cpp PROPERTIES COMPILE_OPTIONS "${common}")
endfunction()
psmc_lane_flags()
# every source (the checked test library, tests/CMakeLists.txt)
set(PSMC_SOURCES ${PSMC_CORE_SOURCES} ${PSMC_IO_SOURCES} ${PSMC_SIM_SOURCES})

add_library(psmc_core ${PSMC_LIBRARY_TYPE} ${PSMC_CORE_SOURCES})
add_library(psmc_io ${PSMC_LIBRARY_TYPE} ${PSMC_IO_SOURCES})
add_library(psmc_sim ${PSMC_LIBRARY_TYPE} ${PSMC_SIM_SOURCES})
add_library(psmc::core ALIAS psmc_core)
add_library(psmc::io ALIAS psmc_io)
add_library(psmc::sim ALIAS psmc_sim)
target_link_libraries(psmc_core
  PUBLIC Eigen3::Eigen
  PRIVATE ${SLICOT_LIBRARY} ${LAPACK_LIBRARIES} gfortran)
# yaml-cpp is PUBLIC: psmc/io/yaml_util.hpp (YamlCursor) includes <yaml-cpp/yaml.h>
target_link_libraries(psmc_io
  PUBLIC psmc_core yaml-cpp
  PRIVATE ${urdfdom_LIBRARIES} ${TINYXML_LIBRARY} ${CMAKE_DL_LIBS})
target_include_directories(psmc_io SYSTEM PRIVATE ${urdfdom_INCLUDE_DIRS})
target_link_libraries(psmc_sim
  PUBLIC psmc_io psmc_core
  PRIVATE ${MUJOCO_LIBRARY} Boost::headers TBB::tbb)
foreach(t psmc_core psmc_io psmc_sim)
  target_include_directories(${t} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_compile_options(${t} PRIVATE ${PSMC_WARNINGS})
  if(PSMC_SHARED)
    # each layer links with only its declared dependencies (an io function calling sim fails here)
    target_link_options(${t} PRIVATE LINKER:--no-undefined)
    # calls between a shared library's own functions stay direct (and inlinable) under -fPIC
    if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
      target_compile_options(${t} PRIVATE -fno-semantic-interposition)
    endif()
  endif()
  if(PSMC_CHECKED)
    target_compile_definitions(${t} PUBLIC EIGEN_RUNTIME_NO_MALLOC)
    target_compile_options(${t} PRIVATE -UNDEBUG -O1)
  endif()
  # installed, the three find each other in the same lib/ directory, wherever the prefix is moved
  set_target_properties(${t} PROPERTIES POSITION_INDEPENDENT_CODE ON
    VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR}
    INSTALL_RPATH "$ORIGIN")
endforeach()
set_target_properties(psmc_core PROPERTIES EXPORT_NAME core)
set_target_properties(psmc_io PROPERTIES EXPORT_NAME io)
set_target_properties(psmc_sim PROPERTIES EXPORT_NAME sim)
# everything: the three layers (the target existing consumers link)
add_library(psmc INTERFACE)
add_library(psmc::psmc ALIAS psmc)
target_link_libraries(psmc INTERFACE psmc_sim psmc_io psmc_core)

# The build tree as a data prefix: build/share/psmc/{models,scenarios,studies,tools} link to the source
# tree, so the libraries in build/ find the data next to them as installed ones do in
# <prefix>/share/psmc (src/io/paths.cpp); no source path is compiled into a library.
file(MAKE_DIRECTORY ${CMAKE_BINARY_DIR}/share/psmc)
foreach(d models scenarios studies tools)
  if(NOT EXISTS ${CMAKE_BINARY_DIR}/share/psmc/${d})
    file(CREATE_LINK ${CMAKE_CURRENT_SOURCE_DIR}/${d} ${CMAKE_BINARY_DIR}/share/psmc/${d} SYMBOLIC)
  endif()
endforeach()

# Rendered video (docs/render.md): the only target that touches GL, which it loads at run time
# (EGL surfaceless, else OSMesa, by dlopen: nothing links a GL library). Static, inside the CLI.
file(GLOB PSMC_RENDER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/render/*.cpp)
add_library(psmc_render STATIC ${PSMC_RENDER_SOURCES})
target_link_libraries(psmc_render PUBLIC psmc_sim PRIVATE ${MUJOCO_LIBRARY} ${urdfdom_LIBRARIES} ${TINYXML_LIBRARY} ${CMAKE_DL_LIBS})
target_include_directories(psmc_render SYSTEM PRIVATE ${urdfdom_INCLUDE_DIRS})
target_compile_options(psmc_render PRIVATE ${PSMC_WARNINGS})
set_target_properties(psmc_render PROPERTIES POSITION_INDEPENDENT_CODE ON)

# The command line tool: build/psmc
file(GLOB PSMC_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/apps/*.cpp)
add_executable(psmc_cli ${PSMC_APP_SOURCES})
set_target_properties(psmc_cli PROPERTIES OUTPUT_NAME psmc RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
target_link_libraries(psmc_cli PRIVATE psmc::psmc psmc_render CLI11::CLI11)
target_compile_options(psmc_cli PRIVATE ${PSMC_WARNINGS})
# `psmc --version` prints the project version
target_compile_definitions(psmc_cli PRIVATE PSMC_VERSION="${PROJECT_VERSION}")
set_target_properties(psmc_cli PROPERTIES INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")

if(PSMC_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(PSMC_PYTHON)
  # Debian's Python, which has NumPy (the python3 first on PATH may be another one)
  set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "the Python the package is built for")
  add_subdirectory(python)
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

# Installation: find_package(psmc [COMPONENTS core io sim]) -> psmc::core, psmc::io, psmc::sim and
# psmc::psmc (all three). Relocatable: no installed file names the build or the source tree
# (tests/install_test.sh moves the prefix and checks).
include(CMakePackageConfigHelpers)
install(TARGETS psmc_core psmc_io psmc_sim psmc EXPORT psmcTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(TARGETS psmc_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/psmc DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
# the shipped data (src/io/paths.cpp finds it from the libraries' location); not the developer tools
install(DIRECTORY models scenarios studies tools DESTINATION ${CMAKE_INSTALL_DATADIR}/psmc
  PATTERN check_includes.py EXCLUDE PATTERN __pycache__ EXCLUDE)
install(EXPORT psmcTargets NAMESPACE psmc:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/psmc)
configure_package_config_file(cmake/psmcConfig.cmake.in ${CMAKE_BINARY_DIR}/psmcConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/psmc)
write_basic_package_version_file(${CMAKE_BINARY_DIR}/psmcConfigVersion.cmake COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_BINARY_DIR}/psmcConfig.cmake ${CMAKE_BINARY_DIR}/psmcConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/psmc)
