"""Shared test helpers: child processes (procs.py), a ZenohBus child for liveliness tests."""
