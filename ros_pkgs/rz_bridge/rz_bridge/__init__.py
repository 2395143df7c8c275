"""The live Foxglove WebSocket bridge: every graph topic, raw CDR with its ros2msg schema."""
