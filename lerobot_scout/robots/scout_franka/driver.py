"""The small driver interface the hardware backend needs, and the depth -> object cloud pipeline.

`ArmDriver` is what an attempt primitive sends (blocking Cartesian moves of a downward-pointing hand in the robot
base frame, the Franka Hand or a suction cup, an immediate stop); `DepthCamera` returns timestamped depth frames.
`object_cloud` turns a frame into the object's points in the task frame: back-projection with the pinhole
intrinsics, base <- camera extrinsics, task <- base, workspace crop, table removal and the largest connected
cluster as the object (the instance segmentation of a tabletop scene with one object).
"""

from __future__ import annotations

import abc
from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree


class CameraError(RuntimeError):
    """A depth frame is missing, stale or shows no object: never replaced by a zero cloud."""


@dataclass
class DepthFrame:
    """One depth image (metres, 0 or NaN where unknown) with its pinhole intrinsics and capture time."""

    depth_m: np.ndarray  # (H, W) float
    fx_px: float
    fy_px: float
    cx_px: float
    cy_px: float
    timestamp_s: float  # same clock as the backend's `clock` (time.time by default)


class ArmDriver(abc.ABC):
    """A 7-DoF arm with a downward-pointing hand, moved in Cartesian space (robot base frame, metres)."""

    @abc.abstractmethod
    def connect(self) -> None: ...

    @abc.abstractmethod
    def disconnect(self) -> None: ...

    @abc.abstractmethod
    def stop(self) -> None:
        """Stop any motion now (also from an exception handler); must be safe to call at any time."""

    @abc.abstractmethod
    def move_to(self, position_m: np.ndarray, yaw_rad: float, speed_m_s: float) -> None:
        """Blocking straight-line move of the hand to `position_m` (base frame), hand down, turned by `yaw_rad`."""

    @abc.abstractmethod
    def grasp(self, force_n: float, speed_m_s: float) -> bool:
        """Close the fingers until they hold with `force_n`; whether something is held."""

    @abc.abstractmethod
    def release(self, speed_m_s: float) -> None:
        """Open the fingers fully."""

    def set_suction(self, on: bool) -> None:
        """Switch a suction cup; a driver without one refuses."""
        raise NotImplementedError(f"{type(self).__name__} has no suction cup (task 'door' needs one)")


class DepthCamera(abc.ABC):
    @abc.abstractmethod
    def connect(self) -> None: ...

    @abc.abstractmethod
    def disconnect(self) -> None: ...

    @abc.abstractmethod
    def read(self) -> DepthFrame | None:
        """The newest depth frame, or None if the camera delivered none."""


def transform_points(transform: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Apply a 4x4 homogeneous transform to (M, 3) points."""
    return points @ transform[:3, :3].T + transform[:3, 3]


def depth_to_camera_points(frame: DepthFrame) -> np.ndarray:
    """(M, 3) points in the camera's optical frame (x right, y down, z forward) of every valid depth pixel."""
    depth = np.asarray(frame.depth_m, dtype=np.float64)
    rows, cols = np.nonzero(np.isfinite(depth) & (depth > 0))
    z = depth[rows, cols]
    return np.stack([(cols + 0.5 - frame.cx_px) / frame.fx_px * z, (rows + 0.5 - frame.cy_px) / frame.fy_px * z, z],
                    axis=1)


def largest_cluster(points: np.ndarray, radius_m: float) -> np.ndarray:
    """The points of the largest set connected by neighbours closer than `radius_m`."""
    if len(points) == 0:
        return points
    pairs = cKDTree(points).query_pairs(radius_m, output_type="ndarray")
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(len(points), len(points)))
    _, labels = connected_components(graph, directed=False)
    return points[labels == np.bincount(labels).argmax()]


def object_cloud(frame: DepthFrame, base_T_camera: np.ndarray, task_T_base: np.ndarray, workspace_min_m,
                 workspace_max_m, table_clearance_m: float, cluster_radius_m: float) -> np.ndarray:
    """The object's points in the task frame; `CameraError` if none are left."""
    task_T_camera = task_T_base @ base_T_camera
    points = transform_points(task_T_camera, depth_to_camera_points(frame))
    low, high = np.asarray(workspace_min_m), np.asarray(workspace_max_m)
    inside = np.all((points >= low) & (points <= high), axis=1) & (points[:, 2] > table_clearance_m)
    cloud = largest_cluster(points[inside], cluster_radius_m)
    if len(cloud) == 0:
        raise CameraError("no object point in the workspace after cropping and table removal; check the "
                          "extrinsics (docs/real_robot.md) and that the object is in view")
    return cloud.astype(np.float32)
