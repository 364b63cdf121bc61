find_package(benchmark REQUIRED)
find_package(Threads REQUIRED)
file(GLOB PSMC_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
add_executable(psmc_bench ${PSMC_BENCH_SOURCES})
target_link_libraries(psmc_bench PRIVATE psmc::psmc benchmark::benchmark_main Threads::Threads ${MUJOCO_LIBRARY} ${orocos_kdl_LIBRARIES})
target_include_directories(psmc_bench PRIVATE ${orocos_kdl_INCLUDE_DIRS})
# The soak run (docs/hardening.md; one simulated hour; not part of `make test` or `make bench`):
#   ./build/bench/psmc_soak [SCENARIO] [--minutes M]
add_executable(psmc_soak soak.cpp)
target_link_libraries(psmc_soak PRIVATE psmc::psmc)
target_compile_definitions(psmc_soak PRIVATE PSMC_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
target_compile_options(psmc_soak PRIVATE ${PSMC_WARNINGS})
