"""One readable JAX module per algorithm, plus the shared parts in algorithms.common."""
