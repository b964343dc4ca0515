"""Benchmarks (not a shipped package): ``python -m benchmarks`` writes docs/benchmarks.md."""
