# The whole graph: up to four corners and the MCAP recorder.
# ros2 launch rz_bringup graph.launch.yaml bag:=/tmp/drive use_fr:=true record_topics:='[...]'
launch:
- arg:
    name: bag
    default: rz_bag
    description: bag directory the recorder creates
- arg:
    name: params_file
    default: $(find-pkg-share rz_bringup)/config/default.yaml
- arg: {name: use_fl, default: "true"}
- arg: {name: use_fr, default: "false"}
- arg: {name: use_rl, default: "false"}
- arg: {name: use_rr, default: "false"}
- arg:
    name: record_topics
    default: '["/fl/suspension/travel", "/fl/ground_truth/normal_reaction", "/fl/ground_truth/state", "/fl/peak_friction", "/fl/normal_reaction", "/fl/margins", "/fl/limits", "/diagnostics"]'
    description: absolute topic names to record
- include:
    file: $(find-pkg-share rz_bringup)/launch/corner.launch.yaml
    if: $(var use_fl)
    arg:
    - {name: corner, value: fl}
    - {name: params_file, value: $(var params_file)}
- include:
    file: $(find-pkg-share rz_bringup)/launch/corner.launch.yaml
    if: $(var use_fr)
    arg:
    - {name: corner, value: fr}
    - {name: params_file, value: $(var params_file)}
- include:
    file: $(find-pkg-share rz_bringup)/launch/corner.launch.yaml
    if: $(var use_rl)
    arg:
    - {name: corner, value: rl}
    - {name: params_file, value: $(var params_file)}
- include:
    file: $(find-pkg-share rz_bringup)/launch/corner.launch.yaml
    if: $(var use_rr)
    arg:
    - {name: corner, value: rr}
    - {name: params_file, value: $(var params_file)}
- node:
    pkg: rz_bag
    exec: recorder
    name: recorder
    output: screen
    param:
    - from: $(var params_file)
    - {name: output, value: $(var bag)}
    - {name: topics, value: $(var record_topics)}
