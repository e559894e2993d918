"""Episode loops, statistics and the paper's experiments."""
