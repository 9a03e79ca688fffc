"""The one root of every error a user of the testbed can cause or meet.

The command line prints a ``TestbedError`` as one line (no traceback) and exits with status 2.
Subclasses also derive from the builtin a caller would expect (``ValueError``, ``KeyError``,
``RuntimeError``), so library code that catches those keeps working.
"""

from __future__ import annotations

__all__ = ["TestbedError", "ConfigError", "SimulationError", "StreamError", "DatasetError", "OutputError"]


class TestbedError(Exception):
    """Base class of the errors the testbed reports to its users."""

    __test__ = False  # not a test class, whatever its name says to pytest


class ConfigError(TestbedError, ValueError):
    """A configuration value, override or command-line argument is wrong (names the key and what is allowed)."""


class SimulationError(TestbedError, RuntimeError):
    """The physics diverged or MuJoCo warned during a run (names the time, the quantity and a likely cause)."""


class StreamError(TestbedError, RuntimeError):
    """A sensor stream produced values that cannot be used (e.g. non-finite readings)."""


class DatasetError(TestbedError, ValueError):
    """A dataset on disk is missing, corrupted, locked or does not match the requested configuration."""


class OutputError(TestbedError, OSError):
    """An output path cannot be written (checked before any work starts)."""
