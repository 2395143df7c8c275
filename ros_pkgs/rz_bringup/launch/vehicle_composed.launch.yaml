# A real vehicle's observer, monitor and (with the recorder role) recorder in ONE process (rz_bringup composed,
# rz vehicle --layout composed): their own data topics (R_z, margins) go from node to node in process
# (rz_ros.local_bus); the driver's travel arrives over DDS as in separate processes. No simulator.
# streams: corner (an observer and monitor per corner of corners) or vehicle (the vehicle's one of each, on the
# JointState that carries every corner). The parameters are in params_file (/** and /<corner>/** or /vehicle/**).
#   ros2 launch rz_bringup vehicle_composed.launch.yaml params_file:=run.yaml roles:=observer,monitor,recorder
launch:
- arg:
    name: params_file
    description: ros__parameters file (sections /** and /<corner>/** or /vehicle/**)
- arg:
    name: roles
    default: observer,monitor
    description: the roles this process hosts, comma-separated (add recorder to record)
- arg:
    name: streams
    default: corner
    description: corner (per-corner topics) or vehicle (one JointState and one WheelLoads for every corner)
- arg:
    name: corners
    default: fl,fr,rl,rr
    description: comma-separated corners (per corner with streams corner)
- arg:
    name: bag
    default: rz_vehicle_bag
    description: bag directory the recorder creates
- arg:
    name: record_topics
    default: '[]'
    description: absolute topic names to record
- arg:
    name: max_bag_size
    default: "0"
    description: recorder splits the bag when a file reaches this many bytes (0 = no size limit)
- arg:
    name: max_bag_duration
    default: "600.0"
    description: recorder splits the bag when a file spans more than this many seconds (0 = no splitting)
- arg:
    name: autostart
    default: "true"
    description: observer and monitor configure and activate themselves
- node:
    pkg: rz_bringup
    exec: composed
    args: --roles $(var roles) --streams $(var streams) --corners $(var corners)
    output: screen
    param:
    - from: $(var params_file)
    - {name: autostart, value: $(var autostart)}
    - {name: output, value: $(var bag)}
    - {name: topics, value: $(var record_topics)}
    - {name: max_bag_size, value: $(var max_bag_size)}
    - {name: max_bag_duration, value: $(var max_bag_duration)}
    - {name: scenario_file, value: $(var params_file)}
