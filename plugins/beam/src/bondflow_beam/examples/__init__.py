"""Model builders of the source paper's examples (used by the repository's examples, tests, benchmarks)."""
