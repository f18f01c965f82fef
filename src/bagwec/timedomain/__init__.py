"""timedomain."""
