"""Shared settings of the Python suite (docs/python.md)."""


def pytest_configure(config):
    # timing measurements: ctest runs them alone (python_serial, RUN_SERIAL), not in the main run
    config.addinivalue_line("markers", "serial: a timing measurement that needs the machine to itself")
