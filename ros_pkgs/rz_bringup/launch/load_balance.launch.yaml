# The vehicle-level sensor check beside a 4-corner graph (or the vehicle's own observers):
# /vehicle subscribes to /fl, /fr, /rl, /rr normal_reaction and publishes "vehicle: load balance"
# on /diagnostics. `rz graph --corners fl,fr,rl,rr` starts it from this file.
#   ros2 launch rz_bringup load_balance.launch.yaml params_file:=<the graph's parameter file>
launch:
- arg:
    name: params_file
    default: $(find-pkg-share rz_bringup)/config/default.yaml
    description: ros__parameters file shared with the observers (corner.*, traction.*, estimator.*, balance.*)
- arg:
    name: autostart
    default: "true"
    description: configure and activate at start-up; false leaves it unconfigured for a lifecycle manager
- arg:
    name: lockstep
    default: "false"
    description: follow the four observers' progress in lockstep (lockstep.enabled)
- arg:
    name: use_sim_time
    default: "false"
    description: follow the simulator's /clock
- node:
    pkg: rz_monitor
    exec: load_balance
    name: vehicle
    output: screen
    param:
    - from: $(var params_file)
    - {name: autostart, value: $(var autostart)}
    - {name: lockstep.enabled, value: $(var lockstep)}
    - {name: use_sim_time, value: $(var use_sim_time)}
