"""The chapters simulations: one interactive widget per file."""
