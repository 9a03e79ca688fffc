"""Scenarios of the testbed (one module each, listed in ``scenarios.registry``) and the ``testbed`` CLI."""
