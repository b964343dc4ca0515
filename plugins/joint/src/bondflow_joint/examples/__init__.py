"""Ready-made mechanisms of bondflow-joint (model builders used by examples, tests and benchmarks)."""
