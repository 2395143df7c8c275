"""Monitoring: the boundaries of R_z, the margin alarms, the monitor and the vehicle's load balance."""
