"""handshake_ros: human-like hand reaching for robot handshakes, learnt from human-human
skeleton recordings. The core imports neither rclpy nor any *_msgs package."""

__version__ = '0.1.0'
