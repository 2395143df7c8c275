# diagnostic_aggregator analyzers for the rz graph: one group per corner, the recorder, and the
# vehicle-level load-balance check (4 corners only).
#   ros2 run diagnostic_aggregator aggregator_node --ros-args --params-file diagnostic_aggregator.yaml
# (the aggregator node is named "analyzers"; it reads /diagnostics and publishes /diagnostics_agg).
#
# The aggregator matches status *names* only (never hardware_id). Every rz corner publishes the same
# bare names ("monitor: bearing capacity"), so grouping per corner needs the nodes to run with
# diagnostic_updater.use_fqn: true, which makes the names "<fully qualified node>: <task>":
# "/fl/monitor: bearing capacity", "/fl/observer: travel input", "/recorder: bag",
# "/vehicle: load balance".
# `rz graph --params` with that setting, or the launch files' params_file, gives them.
#
# Each leaf lists its statuses under `expected` (exact names; the aggregator also reports an
# expected status that never arrives), so each status lands in exactly one leaf and a new,
# unlisted one shows up under "Other".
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
          expected: ['/fl/observer: travel input']
        bearing:
          type: diagnostic_aggregator/GenericAnalyzer
          path: bearing
          expected: ['/fl/monitor: bearing capacity']
        traction:
          type: diagnostic_aggregator/GenericAnalyzer
          path: traction
          expected: ['/fl/monitor: traction']
        steering:
          type: diagnostic_aggregator/GenericAnalyzer
          path: steering
          expected: ['/fl/monitor: steering']
    fr:
      type: diagnostic_aggregator/AnalyzerGroup
      path: fr
      analyzers:
        input:
          type: diagnostic_aggregator/GenericAnalyzer
          path: observer input
          expected: ['/fr/observer: travel input']
        bearing:
          type: diagnostic_aggregator/GenericAnalyzer
          path: bearing
          expected: ['/fr/monitor: bearing capacity']
        traction:
          type: diagnostic_aggregator/GenericAnalyzer
          path: traction
          expected: ['/fr/monitor: traction']
        steering:
          type: diagnostic_aggregator/GenericAnalyzer
          path: steering
          expected: ['/fr/monitor: steering']
    rl:
      type: diagnostic_aggregator/AnalyzerGroup
      path: rl
      analyzers:
        input:
          type: diagnostic_aggregator/GenericAnalyzer
          path: observer input
          expected: ['/rl/observer: travel input']
        bearing:
          type: diagnostic_aggregator/GenericAnalyzer
          path: bearing
          expected: ['/rl/monitor: bearing capacity']
        traction:
          type: diagnostic_aggregator/GenericAnalyzer
          path: traction
          expected: ['/rl/monitor: traction']
        steering:
          type: diagnostic_aggregator/GenericAnalyzer
          path: steering
          expected: ['/rl/monitor: steering']
    rr:
      type: diagnostic_aggregator/AnalyzerGroup
      path: rr
      analyzers:
        input:
          type: diagnostic_aggregator/GenericAnalyzer
          path: observer input
          expected: ['/rr/observer: travel input']
        bearing:
          type: diagnostic_aggregator/GenericAnalyzer
          path: bearing
          expected: ['/rr/monitor: bearing capacity']
        traction:
          type: diagnostic_aggregator/GenericAnalyzer
          path: traction
          expected: ['/rr/monitor: traction']
        steering:
          type: diagnostic_aggregator/GenericAnalyzer
          path: steering
          expected: ['/rr/monitor: steering']
    recorder:
      type: diagnostic_aggregator/GenericAnalyzer
      path: recorder
      expected: ['/recorder: bag']
    vehicle:
      type: diagnostic_aggregator/GenericAnalyzer
      path: vehicle
      expected: ['/vehicle: load balance']
