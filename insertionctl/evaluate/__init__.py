"""Trial statistics and run outputs."""
