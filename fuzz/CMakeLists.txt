# libFuzzer harnesses, one per input the tool reads (docs/hardening.md). Built with clang:
#   make fuzz FUZZ_SECONDS=N   — runs each for N seconds on a corpus seeded from models/ and scenarios/
file(GLOB PSMC_FUZZ_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_*.cpp)
foreach(src ${PSMC_FUZZ_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE psmc::psmc)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  target_compile_options(${name} PRIVATE ${PSMC_WARNINGS} -fsanitize=fuzzer-no-link)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
endforeach()
