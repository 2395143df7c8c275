# The worst margins of every wheel over a window, and the boundaries at those samples.
#
# SI units [N]. A margin is positive while the boundary is kept, negative once it is crossed:
#   bearing  = W_s - R_z             (Terzaghi bearing capacity of the soil, eqs 10-11)
#   traction = R_z - R_z^min         (eq 13, floored at the contact load)
#   steering = R_z - 0.2 R_z,s       (the steering limit)
# One entry per corner, in the order of the observer's WheelLoads. A corner with no estimate in
# the window has valid false and zeros in its other entries.

# stamp: the last sample of the window; frame_id: the vehicle's base frame.
std_msgs/Header header
string[] corner
# Whether the corner had an estimate in this window.
bool[] valid
float64[] bearing_margin
float64[] traction_margin
float64[] steering_margin
# W_s [N] at the sample of the worst bearing margin.
float64[] bearing_capacity
# R_z^min [N] at the sample of the worst traction margin.
float64[] traction_limit
# 0.2 R_z,s [N] (or the contact load, whichever is larger) at the sample of the worst steering margin.
float64[] steering_limit
