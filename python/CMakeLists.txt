# The Python package psmc (docs/python.md): the extension psmc._psmc and the pure-Python part,
# assembled in build/python/psmc/ so that PYTHONPATH=build/python /usr/bin/python3 -c "import psmc"
# works; installed into the Debian Python's dist-packages under the prefix.
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 CONFIG REQUIRED)
pybind11_add_module(_psmc MODULE psmc_module.cpp)
target_link_libraries(_psmc PRIVATE psmc::sim psmc::io psmc::core)
set(PSMC_PYTHON_DIR ${CMAKE_BINARY_DIR}/python/psmc)
set_target_properties(_psmc PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${PSMC_PYTHON_DIR}
                                       INSTALL_RPATH "$ORIGIN/../../../../${CMAKE_INSTALL_LIBDIR}")
# the pure-Python part next to the extension
file(GLOB PSMC_PYTHON_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/psmc/*.py)
foreach(f ${PSMC_PYTHON_SOURCES})
  get_filename_component(name ${f} NAME)
  configure_file(${f} ${PSMC_PYTHON_DIR}/${name} COPYONLY)
endforeach()
add_custom_target(python DEPENDS _psmc)
# Debian's Python looks in PREFIX/lib/python3/dist-packages (whatever the libraries' LIBDIR)
set(PSMC_PYTHON_INSTALL_DIR lib/python3/dist-packages/psmc)
install(TARGETS _psmc LIBRARY DESTINATION ${PSMC_PYTHON_INSTALL_DIR})
install(FILES ${PSMC_PYTHON_SOURCES} DESTINATION ${PSMC_PYTHON_INSTALL_DIR})

# the package's tests (tests/python/) with pytest against the built package and the CLI; the
# timing measurement (marker serial) runs alone, and each example of examples/python/ runs briefly
if(PSMC_BUILD_TESTS)
  set(PSMC_PYTHON_TEST_ENV "PYTHONPATH=${CMAKE_BINARY_DIR}/python;PSMC_SOURCE_DIR=${CMAKE_SOURCE_DIR};PSMC_CLI=$<TARGET_FILE:psmc_cli>;MPLBACKEND=Agg")
  add_test(NAME python COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider -m "not serial and not dask" ${CMAKE_SOURCE_DIR}/tests/python)
  add_test(NAME python_serial COMMAND ${Python_EXECUTABLE} -m pytest -q -s -p no:cacheprovider -m serial ${CMAKE_SOURCE_DIR}/tests/python)
  # psmc.sweep on a Dask LocalCluster of two worker processes (a few seconds to start)
  add_test(NAME python_dask COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider -m dask ${CMAKE_SOURCE_DIR}/tests/python)
  set_tests_properties(python python_serial python_dask PROPERTIES ENVIRONMENT "${PSMC_PYTHON_TEST_ENV}")
  set_tests_properties(python_dask PROPERTIES TIMEOUT 120)
  set_tests_properties(python_serial PROPERTIES RUN_SERIAL TRUE)
  set(PSMC_PYTHON_EXAMPLES ${CMAKE_SOURCE_DIR}/examples/python)
  set(PSMC_PYTHON_EXAMPLE_OUT ${CMAKE_BINARY_DIR}/python_examples)
  add_test(NAME python_example_lambda_sweep
           COMMAND ${Python_EXECUTABLE} ${PSMC_PYTHON_EXAMPLES}/lambda_sweep.py ${PSMC_PYTHON_EXAMPLE_OUT}/lambda_sweep --check)
  add_test(NAME python_example_numpy_plant
           COMMAND ${Python_EXECUTABLE} ${PSMC_PYTHON_EXAMPLES}/numpy_plant.py ${PSMC_PYTHON_EXAMPLE_OUT}/numpy_plant --check)
  add_test(NAME python_example_own_urdf
           COMMAND ${Python_EXECUTABLE} ${PSMC_PYTHON_EXAMPLES}/own_urdf.py ${PSMC_PYTHON_EXAMPLE_OUT}/own_urdf --duration 2.0 --check)
  set_tests_properties(python_example_lambda_sweep python_example_numpy_plant python_example_own_urdf
                       PROPERTIES ENVIRONMENT "${PSMC_PYTHON_TEST_ENV}")
endif()
