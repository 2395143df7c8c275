"""The margin monitor node."""
