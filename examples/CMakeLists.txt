# Programs using the installed library (README.md, "Using the library"):
#   cmake -S examples -B build-example -DCMAKE_PREFIX_PATH=<prefix> && cmake --build build-example
# tests/install_test.sh builds them against a moved install prefix and runs each briefly.
cmake_minimum_required(VERSION 3.22)
project(psmc_example LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

find_package(psmc 0.1 REQUIRED COMPONENTS core io)
add_executable(readme_snippet readme_snippet.cpp)
# psmc::core: the model, dynamics and controllers (Eigen); psmc::io: load_default_robot (the
# robot files; yaml-cpp). psmc::sim would add the simulator and default_params; psmc::psmc is all three.
target_link_libraries(readme_snippet PRIVATE psmc::core psmc::io)

# An embedded 1 kHz control loop (SCHED_FIFO where permitted, clock_nanosleep; period jitter and
# worst-case update time) and a ros2_control-style wrapper sketch: the core's real-time
# interface, the robot from psmc::io, threads from the C++ library.
find_package(Threads REQUIRED)
add_executable(embedded_loop embedded_loop.cpp)
target_link_libraries(embedded_loop PRIVATE psmc::core psmc::io Threads::Threads)
add_executable(ros2_style_controller ros2_style_controller.cpp)
target_link_libraries(ros2_style_controller PRIVATE psmc::core psmc::io)
