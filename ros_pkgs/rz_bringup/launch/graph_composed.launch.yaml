# The whole graph as graph.launch.yaml starts it (the same nodes, topics, QoS and parameters),
# but in ONE process: rz_bringup's `composed` hosts corner_sim, observer and monitor for each
# corner and the recorder on one executor, so every hop inside the graph is Fast DDS's
# intra-process delivery (no shared memory, no wake-up of another process). This is what
# `rz graph --layout composed` runs; see docs/topics.md "Message budget".
#   ros2 launch rz_bringup graph_composed.launch.yaml bag:=/tmp/drive corners:=fl,fr,rl,rr record_topics:='[...]'
launch:
- arg:
    name: bag
    default: rz_bag
    description: bag directory the recorder creates
- arg:
    name: corners
    default: fl
    description: comma-separated corners (namespaces) among fl, fr, rl, rr
- arg:
    name: params_file
    default: $(find-pkg-share rz_bringup)/config/default.yaml
    description: ros__parameters file shared by the nodes
- arg:
    name: wait_for
    default: '["suspension/travel:2", "ground_truth/normal_reaction:1", "ground_truth/state:1", "peak_friction:2", "normal_reaction:2", "margins:1", "limits:1"]'
    description: subscriber counts each simulated corner waits for before its first sample
- arg:
    name: max_bag_size
    default: "0"
    description: recorder splits the bag when a file reaches this many bytes (0 = no splitting)
- arg:
    name: max_bag_duration
    default: "0.0"
    description: recorder splits the bag when a file spans more than this many seconds (0 = no splitting)
- arg:
    name: record_topics
    default: '["/fl/suspension/travel", "/fl/ground_truth/normal_reaction", "/fl/ground_truth/state", "/fl/peak_friction", "/fl/normal_reaction", "/fl/margins", "/fl/limits", "/diagnostics"]'
    description: absolute topic names to record
- arg:
    name: lockstep
    default: "false"
    description: run in lockstep (every node's lockstep.enabled); the consumers and the recorder's upstream come from params_file (lockstep.consumers in /**, lockstep.upstream in /recorder)
- arg:
    name: use_sim_time
    default: "false"
    description: every node follows the simulator's /clock (with lockstep, or a real_time_factor other than 1)
- arg:
    name: autostart
    default: "true"
    description: observer and monitor configure and activate themselves; false leaves them unconfigured for a lifecycle manager (then the simulator waits for their subscriptions)
- node:
    pkg: rz_bringup
    exec: composed
    args: --roles corner_sim,observer,monitor,recorder --corners $(var corners)
    output: screen
    param:
    - from: $(var params_file)
    - {name: autostart, value: $(var autostart)}
    - {name: lockstep.enabled, value: $(var lockstep)}
    - {name: use_sim_time, value: $(var use_sim_time)}
    - name: wait_for
      value: $(var wait_for)
    - {name: output, value: $(var bag)}
    - {name: topics, value: $(var record_topics)}
    - {name: max_bag_size, value: $(var max_bag_size)}
    - {name: max_bag_duration, value: $(var max_bag_duration)}
    - {name: scenario_file, value: $(var params_file)}
