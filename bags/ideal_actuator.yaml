# The paper's ideal actuator for the active sample bag (make bags): eq 20 without a force limit, which holds
# the sprung mass still, so the bag shows the wheel hop near 2.1 Hz (the default is a 10 kN actuator).
/**:
  ros__parameters:
    suspension:
      active_force_limit: 0.0
