"""The normal-reaction observer node."""
