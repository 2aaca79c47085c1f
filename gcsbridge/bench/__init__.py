"""Benchmarks and the experiment harness (``gcsbridge bench NAME``): commands, never run by the test suite."""
