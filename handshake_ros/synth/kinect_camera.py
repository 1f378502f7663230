"""A Kinect v2 placed in the room: world (x, y, z up) to the NTU camera frame and images.

NTU camera frame: origin at the IR sensor, X to the sensor's left, Y up, Z out of the
sensor, so X = Y x Z. Depth and colour pixels come from the nominal Kinect v2
pinhole intrinsics; the 5 cm offset between the colour and depth cameras and lens
distortion are not modelled.
"""
from dataclasses import dataclass

import numpy as np

DEPTH_INTRINSICS = (365.456, 365.456, 254.878, 205.395)   # fx, fy, cx, cy; 512 x 424
COLOR_INTRINSICS = (1081.37, 1081.37, 959.5, 539.5)      # 1920 x 1080


@dataclass(frozen=True)
class KinectCamera:
    """Camera pose in the world; rows of `rotation` are the camera axes X, Y, Z."""

    position: np.ndarray
    rotation: np.ndarray

    @classmethod
    def looking_at(cls, position, target):
        """A level camera (no roll) at `position` pointing its Z axis at `target`."""
        position = np.asarray(position, dtype=float)
        z_axis = np.asarray(target, dtype=float) - position
        z_axis /= np.linalg.norm(z_axis)
        y_axis = np.array([0.0, 0.0, 1.0]) - z_axis * z_axis[2]
        y_axis /= np.linalg.norm(y_axis)
        x_axis = np.cross(y_axis, z_axis)
        return cls(position=position, rotation=np.stack([x_axis, y_axis, z_axis]))

    def to_camera(self, points):
        return (np.asarray(points, dtype=float) - self.position) @ self.rotation.T

    def to_world(self, points):
        return np.asarray(points, dtype=float) @ self.rotation + self.position


def project(points_camera, intrinsics):
    """Pixel coordinates (..., 2) of camera-frame points, as NTU stores them (u grows with X)."""
    fx, fy, cx, cy = intrinsics
    p = np.asarray(points_camera, dtype=float)
    z = np.maximum(p[..., 2], 1e-6)
    return np.stack([cx + fx * p[..., 0] / z, cy - fy * p[..., 1] / z], axis=-1)
