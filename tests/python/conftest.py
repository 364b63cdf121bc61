"""Shared settings of the Python suite (docs/python.md)."""


def pytest_configure(config):
    # timing measurements: ctest runs them alone (python_serial, RUN_SERIAL), not in the main run
    config.addinivalue_line("markers", "serial: a timing measurement that needs the machine to itself")
    # a Dask LocalCluster of worker processes: ctest runs them as python_dask, with its own timeout
    config.addinivalue_line("markers", "dask: starts a Dask cluster of worker processes")
