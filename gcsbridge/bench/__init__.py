"""Benchmarks and the experiment harness (``gcsbridge bench NAME``); run as commands, never inside the test
suite."""
