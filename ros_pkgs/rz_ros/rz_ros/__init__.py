"""rclpy glue shared by the rz nodes. The physics stays in :mod:`rz_model`."""
