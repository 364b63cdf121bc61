"""psmc: Proxy-based Sliding Mode Control of compliant-joint robot arms (docs/python.md).

The C++ core over NumPy arrays: the robot model and its dynamics, the equivalent link position
q̄ and the LQ torque-loop design. Errors in the input raise psmc.InputError (a ValueError) with
the file, the key and the message the command line would print.
"""
from ._psmc import Controller, Error, InputError, LqDesign, Robot, design_lq

__all__ = ["Controller", "Error", "InputError", "LqDesign", "Robot", "design_lq"]
