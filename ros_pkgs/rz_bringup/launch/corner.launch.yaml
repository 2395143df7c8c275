# One vehicle corner: simulated corner, observer and monitor in the corner's namespace.
# ros2 launch rz_bringup corner.launch.yaml corner:=fl params_file:=<file>
launch:
- arg:
    name: corner
    default: fl
    description: corner name and namespace (fl, fr, rl, rr)
- arg:
    name: params_file
    default: $(find-pkg-share rz_bringup)/config/default.yaml
    description: ros__parameters file shared by the nodes
- arg:
    name: wait_for
    default: '["suspension/travel:1", "peak_friction:1", "normal_reaction:1"]'
    description: subscriber counts the simulator waits for before its first sample (observer and monitor; no recorder here)
- arg:
    name: lockstep
    default: "false"
    description: run in lockstep (every node's lockstep.enabled); the simulator publishes a sample only once every consumer has finished with the ones before it
- arg:
    name: use_sim_time
    default: "false"
    description: every node follows the simulator's /clock (with lockstep, or a real_time_factor other than 1)
- arg:
    name: lockstep_consumers
    default: '["observer", "monitor"]'
    description: in lockstep, the nodes the simulator waits for, upstream first (relative names are in the corner's namespace)
- arg:
    name: autostart
    default: "true"
    description: observer and monitor configure and activate themselves; false leaves them unconfigured for a lifecycle manager (then the simulator waits for their subscriptions)
- group:
  - push-ros-namespace:
      namespace: $(var corner)
  - node:
      pkg: rz_monitor
      exec: monitor
      name: monitor
      output: screen
      param:
      - from: $(var params_file)
      - {name: autostart, value: $(var autostart)}
      - {name: lockstep.enabled, value: $(var lockstep)}
      - {name: use_sim_time, value: $(var use_sim_time)}
  - node:
      pkg: rz_observer
      exec: observer
      name: observer
      output: screen
      param:
      - from: $(var params_file)
      - {name: autostart, value: $(var autostart)}
      - {name: lockstep.enabled, value: $(var lockstep)}
      - {name: use_sim_time, value: $(var use_sim_time)}
  - node:
      pkg: sim_publisher
      exec: corner_sim
      name: corner_sim
      output: screen
      param:
      - from: $(var params_file)
      - name: wait_for
        value: $(var wait_for)
      - {name: lockstep.enabled, value: $(var lockstep)}
      - {name: use_sim_time, value: $(var use_sim_time)}
      - name: lockstep.consumers
        value: $(var lockstep_consumers)
