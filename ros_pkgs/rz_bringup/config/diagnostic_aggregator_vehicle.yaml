# diagnostic_aggregator analyzers for the rz graph on the vehicle streams (`--streams vehicle`, and
# `rz vehicle`): one group per corner, the recorder, and the vehicle-level load balance.
#   ros2 run diagnostic_aggregator aggregator_node --ros-args --params-file diagnostic_aggregator_vehicle.yaml
# (the aggregator node is named "analyzers"; it reads /diagnostics and publishes /diagnostics_agg).
#
# One vehicle node reports every corner, so its bare names repeat once per corner ("monitor: bearing
# capacity", hardware_id fl, fr, ...). With diagnostic_updater.use_fqn: true each corner's task also carries
# its corner, whatever the number of corners: "/vehicle/monitor: fl bearing capacity", "/vehicle/observer: fl travel input"; the load
# balance, one per vehicle, stays "/vehicle/monitor: load balance". The aggregator matches names only,
# so run the nodes with that setting (`rz graph --params`, or the launch files' params_file).
#
# Each leaf lists its statuses under `expected`, as diagnostic_aggregator.yaml (the per-corner
# layout's) does.
analyzers:
  ros__parameters:
    path: rz
    fl:
      type: diagnostic_aggregator/AnalyzerGroup
      path: fl
      analyzers:
        input:
          type: diagnostic_aggregator/GenericAnalyzer
          path: observer input
          expected: ['/vehicle/observer: fl travel input']
        bearing:
          type: diagnostic_aggregator/GenericAnalyzer
          path: bearing
          expected: ['/vehicle/monitor: fl bearing capacity']
        traction:
          type: diagnostic_aggregator/GenericAnalyzer
          path: traction
          expected: ['/vehicle/monitor: fl traction']
        steering:
          type: diagnostic_aggregator/GenericAnalyzer
          path: steering
          expected: ['/vehicle/monitor: fl steering']
    fr:
      type: diagnostic_aggregator/AnalyzerGroup
      path: fr
      analyzers:
        input:
          type: diagnostic_aggregator/GenericAnalyzer
          path: observer input
          expected: ['/vehicle/observer: fr travel input']
        bearing:
          type: diagnostic_aggregator/GenericAnalyzer
          path: bearing
          expected: ['/vehicle/monitor: fr bearing capacity']
        traction:
          type: diagnostic_aggregator/GenericAnalyzer
          path: traction
          expected: ['/vehicle/monitor: fr traction']
        steering:
          type: diagnostic_aggregator/GenericAnalyzer
          path: steering
          expected: ['/vehicle/monitor: fr steering']
    rl:
      type: diagnostic_aggregator/AnalyzerGroup
      path: rl
      analyzers:
        input:
          type: diagnostic_aggregator/GenericAnalyzer
          path: observer input
          expected: ['/vehicle/observer: rl travel input']
        bearing:
          type: diagnostic_aggregator/GenericAnalyzer
          path: bearing
          expected: ['/vehicle/monitor: rl bearing capacity']
        traction:
          type: diagnostic_aggregator/GenericAnalyzer
          path: traction
          expected: ['/vehicle/monitor: rl traction']
        steering:
          type: diagnostic_aggregator/GenericAnalyzer
          path: steering
          expected: ['/vehicle/monitor: rl steering']
    rr:
      type: diagnostic_aggregator/AnalyzerGroup
      path: rr
      analyzers:
        input:
          type: diagnostic_aggregator/GenericAnalyzer
          path: observer input
          expected: ['/vehicle/observer: rr travel input']
        bearing:
          type: diagnostic_aggregator/GenericAnalyzer
          path: bearing
          expected: ['/vehicle/monitor: rr bearing capacity']
        traction:
          type: diagnostic_aggregator/GenericAnalyzer
          path: traction
          expected: ['/vehicle/monitor: rr traction']
        steering:
          type: diagnostic_aggregator/GenericAnalyzer
          path: steering
          expected: ['/vehicle/monitor: rr steering']
    recorder:
      type: diagnostic_aggregator/GenericAnalyzer
      path: recorder
      expected: ['/recorder: bag']
    vehicle:
      type: diagnostic_aggregator/GenericAnalyzer
      path: vehicle
      expected: ['/vehicle/monitor: load balance']
