# The tire-soil peak friction coefficient mu_px under every wheel over a window (eq 13's mu_px).
#
# Dimensionless. One entry per corner, in the order of the vehicle's other Wheel* messages.

# stamp: the last sample of the window; frame_id: the vehicle's base frame.
std_msgs/Header header
string[] corner
# Over the window: the least, the mean and the greatest mu_px [-].
float64[] minimum
float64[] mean
float64[] maximum
