# The normal reaction R_z of every wheel of a vehicle at one sample time (eq 5 of the paper).
#
# SI units. R_z is the force of the ground on the tire along +z of the corner's contact frame
# (REP 103, z up): >= 0, 0 with the wheel in the air. One entry per configured corner, in the
# same order in every array and in every message of a stream.
#
# Published by the observer (its estimate) and by the simulator (the ground truth, sigma 0).

# Constants of state: bits, set per corner.
# normal_reaction and sigma hold this sample's value for this corner. Where it is not set they
# are 0 and carry nothing: the corner has no value at this stamp (see the other bits for why).
uint8 VALID = 1
# R_z > 0: the wheel presses on the ground.
uint8 IN_CONTACT = 2
# The estimate fused the unsprung accelerometer's sample of this stamp.
uint8 FUSED = 4
# No value: the estimate is settling after a (re)start.
uint8 SETTLING = 8
# No value: this corner's sample was refused (missing joint, NaN, off-grid stamp, implausible
# estimate); the observer's "travel input" status for the corner says why.
uint8 REFUSED = 16
# sigma holds a 1-sigma for this value (the differentiator estimators give none).
uint8 HAS_SIGMA = 32

# stamp: the travel sample's time; frame_id: the vehicle's base frame (each corner's contact
# frame is <corner>_contact).
std_msgs/Header header
# Corner names: fl, fr, rl, rr, or as configured (e.g. a third axle's ml, mr).
string[] corner
# R_z [N] per corner.
float64[] normal_reaction
# 1-sigma of R_z [N] per corner (the observer's; 0 for the ground truth).
float64[] sigma
# State bits per corner (the constants above).
uint8[] state
