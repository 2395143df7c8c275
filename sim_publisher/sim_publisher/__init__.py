"""The simulated vehicle corner."""
