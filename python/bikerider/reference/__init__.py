"""Independent NumPy implementations of bikerider's computations.

These are written for clarity, not speed, and share no code with the Rust core:
the tests hold the core against them over random valid parameter sets, and the
benchmarks time the core against them.
"""

from . import detailed, detailed_no_torso, extended, nonlinear, whipple

__all__ = ["detailed", "detailed_no_torso", "extended", "nonlinear", "whipple"]
