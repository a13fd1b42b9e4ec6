"""Shared machinery of the SCOUT MuJoCo tasks: one `step()` is one whole attempt (see docs/interaction_contract.md).

`AttemptEnv` owns everything the six tasks have in common: the observation/action spaces of the contract, the
attempt buffer (previous executed action, outcome flag, outcome array), action validation, the physics blow-up
guard, the depth + segmentation point-cloud camera, the RGB viewing camera (with the executed action, the
attempt number and a success tint drawn in), seeding, validation of the constructor arguments and reset
options, the privileged info (`info["privileged"]["hidden_param"]`, on steps only), a physics-only
`judge_attempt` for searches, settling (`simulate_until_rest`: success is judged at rest) and `close()`. A
task subclass only says what its instance is, how an attempt is executed and what success means (the hooks
below).
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass
from pathlib import Path
from collections.abc import Callable
from typing import Any

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium import spaces

logger = logging.getLogger(__name__)

ASSETS_DIR = Path(__file__).resolve().parent / "assets"

# MuJoCo prints its warnings to stdout and appends them to MUJOCO_LOG.TXT in the working directory unless a
# handler is installed; route them to logging instead (only when nobody else installed a handler).
if mujoco.get_mju_user_warning() is None:
    mujoco.set_mju_user_warning(lambda message: logger.warning("MuJoCo: %s", message))

# Warnings that mean the simulation state can no longer be trusted.
_UNSTABLE_WARNINGS = np.array(
    [
        int(mujoco.mjtWarning.mjWARN_INERTIA),  # the mass matrix could not be factorised: nothing integrates
        int(mujoco.mjtWarning.mjWARN_BADQPOS),
        int(mujoco.mjtWarning.mjWARN_BADQVEL),
        int(mujoco.mjtWarning.mjWARN_BADQACC),
        int(mujoco.mjtWarning.mjWARN_BADCTRL),
        int(mujoco.mjtWarning.mjWARN_CONTACTFULL),
        int(mujoco.mjtWarning.mjWARN_CNSTRFULL),
    ]
)
# Everything `mj_step` integrates plus the user inputs (ctrl, mocap, applied forces, active equalities), so that
# restoring a snapshot replays bit-identically.
_STATE_SPEC = mujoco.mjtState.mjSTATE_INTEGRATION



def attempt_reward(is_success: bool) -> float:
    """0 for the attempt that succeeds, -1 for each failed one: an episode's return is minus its failed
    attempts, so `lerobot-eval`'s `sum_reward` gives the attempts to success (1 - sum_reward)."""
    return 0.0 if is_success else -1.0

def require_count(name: str, value: Any) -> int:
    """`value` as a positive int; anything else (1.7, True, "3", 0) is refused naming `name`."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)) or value < 1:
        raise ValueError(f"{name} must be a positive integer, got {value!r}")
    return int(value)


def require_finite(name: str, value: Any, minimum: float | None = None, strictly_above: bool = False) -> float:
    """`value` as a finite float (optionally >= / > `minimum`); NaN, inf, bools and non-numbers are refused."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ValueError(f"{name} must be a finite number, got {value!r}")
    number = float(value)
    if not math.isfinite(number):
        raise ValueError(f"{name} must be a finite number, got {number}")
    if minimum is not None and (number <= minimum if strictly_above else number < minimum):
        relation = ">" if strictly_above else ">="
        raise ValueError(f"{name} must be {relation} {minimum}, got {number}")
    return number


class _ReadOptions(dict):
    """Reset options that remember which keys the task read, so that a misspelt key can be refused."""

    def __init__(self, options: dict[str, Any]) -> None:
        super().__init__(options)
        self.read: set[str] = set()

    def get(self, key: str, default: Any = None) -> Any:
        self.read.add(key)
        return super().get(key, default)

    def __getitem__(self, key: str) -> Any:
        self.read.add(key)
        return super().__getitem__(key)

    def __contains__(self, key: object) -> bool:
        self.read.add(key)
        return super().__contains__(key)


class PhysicsUnstable(Exception):
    """Raised by `AttemptEnv.simulate` when the simulation blew up; `step()` turns it into a failed attempt."""


def load_asset_model(filename: str) -> mujoco.MjModel:
    """Compile an MJCF file shipped in `lerobot_scout/envs/assets/` (so meshes/includes resolve relative to that folder)."""
    return mujoco.MjModel.from_xml_path(str(ASSETS_DIR / filename))


@dataclass
class SampledCloud:
    """Exactly N observed object points (world frame, metres) and the geom each one was seen on (-1: none)."""

    points: np.ndarray  # (N, 3) float32
    geom_ids: np.ndarray  # (N,) int32


class DepthPointCloudCamera:
    """Object point clouds from fixed depth cameras: depth + segmentation render, back-projected to world frame.

    Only pixels whose segmentation id is one of the requested geoms become points, so the table, the hand and
    any other clutter never enter the cloud (a real system would get this from an instance mask). Several
    cameras can be fused to see more sides of an object. The pinhole model uses the camera's vertical `fovy`
    and square pixels (MJCF `<camera fovy=...>`; sensor-size intrinsics are not supported).
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        camera_names: tuple[str, ...],
        width_px: int,
        height_px: int,
        hidden_geom_groups: tuple[int, ...] = (),
    ) -> None:
        self._model = model
        self._renderer = mujoco.Renderer(model, height=height_px, width=width_px)
        self._depth_px = np.empty((height_px, width_px), dtype=np.float32)
        self._rgb_px = np.empty((height_px, width_px, 3), dtype=np.uint8)
        self._option = mujoco.MjvOption()
        for group in hidden_geom_groups:
            self._option.geomgroup[group] = 0
        self._camera_ids: list[int] = []
        self._rays: list[np.ndarray] = []  # per camera: (H*W, 3) camera-frame directions with z = -1
        for name in camera_names:
            camera_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, name)
            if camera_id < 0:
                raise ValueError(f"point-cloud camera {name!r} is not in the model")
            if model.cam_projection[camera_id] != mujoco.mjtProjection.mjPROJ_PERSPECTIVE:
                raise ValueError(f"point-cloud camera {name!r} must be a perspective camera, got an orthographic one")
            focal_px = 0.5 * height_px / math.tan(math.radians(model.cam_fovy[camera_id]) / 2.0)
            cols, rows = np.meshgrid(np.arange(width_px) + 0.5, np.arange(height_px) + 0.5)
            rays = np.stack(
                [(cols - width_px / 2.0) / focal_px, -(rows - height_px / 2.0) / focal_px, -np.ones_like(cols)],
                axis=-1,
            ).reshape(-1, 3)
            self._camera_ids.append(camera_id)
            self._rays.append(rays)

    def capture(self, data: mujoco.MjData, geom_mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """All visible points of the geoms flagged in `geom_mask` (ngeom bools): ((M, 3) float64, (M,) int32)."""
        points, geom_ids = [], []
        for camera_id, rays in zip(self._camera_ids, self._rays):
            depth_buffer, segment_ids = self._render(data, camera_id)
            geom_of_segment = self._object_geom_of_segment(geom_mask)
            ids = geom_of_segment[segment_ids.reshape(-1)]
            keep = np.flatnonzero(ids >= 0)
            depth_m = self._metric_depth_m(depth_buffer.reshape(-1)[keep])
            points_camera = rays[keep] * depth_m[:, None]
            points.append(points_camera @ data.cam_xmat[camera_id].reshape(3, 3).T + data.cam_xpos[camera_id])
            geom_ids.append(ids[keep].astype(np.int32))
        return np.concatenate(points), np.concatenate(geom_ids)

    def _render(self, data: mujoco.MjData, camera_id: int) -> tuple[np.ndarray, np.ndarray]:
        """One segmentation render, read back once into both buffers: the raw depth buffer and the segment id of
        every pixel, in image row order (top row first). `mujoco.Renderer` renders this very same frame (its depth
        mode also renders with segmentation flags) once for depth and again for segmentation; on a software GL
        (EGL on llvmpipe) that render is most of an attempt's time, so it is done once here: the same pixels, the
        same numbers. Uses the Renderer's GL and MjrContext attributes of the pinned mujoco==4.0.1 (EGL, OSMesa
        and GLFW contexts read rows bottom-up, hence the flip)."""
        renderer = self._renderer
        renderer.update_scene(data, camera=camera_id, scene_option=self._option)
        scene = renderer.scene
        scene.flags[mujoco.mjtRndFlag.mjRND_SEGMENT] = True
        scene.flags[mujoco.mjtRndFlag.mjRND_IDCOLOR] = True
        if renderer._gl_context is not None:  # noqa: SLF001
            renderer._gl_context.make_current()  # noqa: SLF001
        mujoco.mjr_render(renderer._rect, scene, renderer._mjr_context)  # noqa: SLF001
        mujoco.mjr_readPixels(self._rgb_px, self._depth_px, renderer._rect, renderer._mjr_context)  # noqa: SLF001
        rgb = np.flipud(self._rgb_px).astype(np.int32)  # GL rows run bottom-up
        return np.flipud(self._depth_px), rgb[..., 0] + (rgb[..., 1] << 8) + (rgb[..., 2] << 16)

    def _object_geom_of_segment(self, geom_mask: np.ndarray) -> np.ndarray:
        """Lookup from a pixel's segment id (0: background, else scene geom segid + 1) to the model geom id if it
        is one of the flagged geoms, else -1 (the decoding `mujoco.Renderer`'s segmentation mode does)."""
        scene = self._renderer.scene
        lookup = np.full(scene.ngeom + 1, -1, dtype=np.int64)
        for geom in scene.geoms[: scene.ngeom]:
            is_object = geom.objtype == mujoco.mjtObj.mjOBJ_GEOM and geom.objid >= 0 and geom_mask[geom.objid]
            if geom.segid != -1 and is_object:
                lookup[geom.segid + 1] = geom.objid
        return lookup

    def _metric_depth_m(self, depth_buffer: np.ndarray) -> np.ndarray:
        """Distance along the optical axis (float32 metres) of raw reversed-Z depth-buffer values, the same
        arithmetic as `mujoco.Renderer`'s depth mode for a perspective camera."""
        extent = self._model.stat.extent
        zfar = np.float32(self._model.vis.map.zfar * extent)
        znear = np.float32(self._model.vis.map.znear * extent)
        c_coef = -(zfar + znear) / (zfar - znear)
        d_coef = -(np.float32(2) * zfar * znear) / (zfar - znear)
        c_coef = np.float32(-0.5) * c_coef - np.float32(0.5)
        d_coef = np.float32(-0.5) * d_coef
        return (d_coef / (depth_buffer.astype(np.float64) + c_coef)).astype(np.float32)

    def close(self) -> None:
        """Free the OpenGL context."""
        self._renderer.close()


class AttemptEnv(gym.Env):
    """A MuJoCo task where one env step executes one whole attempt and observes its outcome.

    Hooks a task implements (all run with `self.model` / `self.data` / `self.np_random` available):

    - `_sample_instance(options) -> float`: draw the instance (hidden value and any visible randomisation)
      from `self.np_random`; honour `options["hidden_param"]`; return the hidden value (modes: their index).
    - `_make_model() -> MjModel`: the model of this instance. Return the same object again to keep the data
      and the renderers (static XML, parameters edited in place); a new object rebuilds them (procedural XML).
    - `_init_scene()`: after `mj_resetData`, put the scene in its initial state (may call `simulate` to let
      objects settle). Its end state is the snapshot every attempt starts from when `keeps_state` is False.
    - `_object_geom_ids() -> array of geom ids`: the geoms whose pixels are object points.
    - `_execute_attempt(action)`: run the attempt with real physics through `simulate` / `move_mocap`.
    - `_is_success() -> bool`: judge the state at the end of the attempt.
    - `expert_action() -> float32 (A,)`: a privileged action that solves the current instance.

    Optional: `_outcome()` (default: the object cloud now; the door returns a flow of `self.scene_cloud`),
    `_repair_action(action)` (post-clip fixes such as normalising a direction).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 4}

    # Task configuration (class attributes, overridden by subclasses).
    keeps_state: bool = False  # False: the scene is reset to its initial state before every attempt
    # What `environment_state[1]` holds: "cloud" (the post-action object cloud) or "flow" (per-point flow of the
    # previous scene, the door). Datasets record it (`meta/info.json["scout_outcome_type"]`) and policies read it.
    outcome_type: str = "cloud"
    # True (continuous tasks with a `hidden_param_range()`): reset reads `options["hidden_param_segment"]` (the OOD
    # split; see `hidden_value_in_segment`).
    supports_hidden_segments: bool = False
    cloud_camera_names: tuple[str, ...] = ("cloud",)
    cloud_width_px: int = 320
    cloud_height_px: int = 240
    cloud_hidden_geom_groups: tuple[int, ...] = ()  # e.g. the hand's group, so it never occludes the object
    view_camera_name: str = "view"
    view_width_px: int = 480
    view_height_px: int = 360
    max_abs_qpos: float = 100.0  # beyond this (metres / radians) the simulation is treated as blown up
    max_abs_qvel: float = 1.0e3
    stability_check_steps: int = 10  # physics steps between two blow-up checks

    def __init__(
        self,
        action_low: np.ndarray,
        action_high: np.ndarray,
        num_points: int = 1200,
        point_noise_std_m: float = 0.0,
        render_mode: str | None = "rgb_array",
    ) -> None:
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be 'rgb_array' or None, got {render_mode!r}")
        self.render_mode = "rgb_array"  # the only mode; None is accepted for gym.make compatibility
        self.num_points = require_count("num_points", num_points)
        self.point_noise_std_m = require_finite("point_noise_std_m", point_noise_std_m, minimum=0.0)
        low = np.asarray(action_low, dtype=np.float32)
        high = np.asarray(action_high, dtype=np.float32)
        self.action_dim = low.shape[0]
        self.action_space = spaces.Box(low=low, high=high, dtype=np.float32)
        # agent_pos[:A] is zero before the first attempt, so its box must also contain 0.
        self.observation_space = spaces.Dict(
            {
                "environment_state": spaces.Box(-np.inf, np.inf, shape=(2, self.num_points, 3), dtype=np.float32),
                "agent_pos": spaces.Box(
                    low=np.append(np.minimum(low, 0.0), 0.0).astype(np.float32),
                    high=np.append(np.maximum(high, 0.0), 1.0).astype(np.float32),
                    dtype=np.float32,
                ),
            }
        )
        self.model: mujoco.MjModel | None = None
        self.data: mujoco.MjData | None = None
        self.hidden_param: float = float("nan")
        self.scene_cloud: SampledCloud | None = None  # the cloud in the latest observation's environment_state[0]
        self._cloud_camera: DepthPointCloudCamera | None = None
        self._view_renderer: mujoco.Renderer | None = None
        self._view_option = mujoco.MjvOption()
        for group in self.cloud_hidden_geom_groups:
            self._view_option.geomgroup[group] = 1
        self._geom_mask = np.zeros(0, dtype=bool)
        self._initial_state = np.zeros(0)
        self._initial_frame: tuple[np.ndarray, np.ndarray] | None = None  # full-resolution cloud of the snapshot
        self._outcome_array = np.zeros((self.num_points, 3), dtype=np.float32)
        self._last_action = np.zeros(self.action_dim, dtype=np.float32)
        self._has_outcome = False
        self._attempts_made = 0  # in this episode (drawn by render())
        self._last_success = False

    # ------------------------------------------------------------------ hooks

    def _sample_instance(self, options: dict[str, Any]) -> float:
        raise NotImplementedError

    def _make_model(self) -> mujoco.MjModel:
        raise NotImplementedError

    def _init_scene(self) -> None:
        """Default: the model's reference configuration (qpos0, mocap at its body pose) is the initial scene."""

    def _object_geom_ids(self) -> np.ndarray:
        raise NotImplementedError

    def _execute_attempt(self, action: np.ndarray) -> None:
        raise NotImplementedError

    def _is_success(self) -> bool:
        raise NotImplementedError

    def expert_action(self) -> np.ndarray:
        raise NotImplementedError

    def _outcome(self) -> np.ndarray:
        """The (N, 3) outcome array after an attempt; default: the object point cloud of the current state."""
        return self.sample_cloud(*self.capture_cloud()).points

    def _repair_action(self, action: np.ndarray) -> tuple[np.ndarray, bool]:
        """Fix a clipped action that is still not executable; return it and whether anything changed."""
        return action, False

    # ------------------------------------------------------------------ gymnasium API

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """Draw a new instance (seeded), build its scene and observe it; no attempt has been made yet."""
        super().reset(seed=seed)
        read_options = _ReadOptions(dict(options or {}))
        self.hidden_param = float(self._sample_instance(read_options))
        unknown = sorted(set(read_options) - read_options.read)
        if unknown:
            raise ValueError(
                f"unknown reset option(s) {unknown} for {type(self).__name__}: expected only the keys it reads "
                f"({sorted(read_options.read)}), got {sorted(read_options)}"
            )
        model = self._make_model()
        if model is not self.model:
            self._close_renderers()
            self.model = model
            self.data = mujoco.MjData(model)
            self._cloud_camera = DepthPointCloudCamera(
                model, self.cloud_camera_names, self.cloud_width_px, self.cloud_height_px, self.cloud_hidden_geom_groups
            )
        mujoco.mj_setConst(self.model, self.data)  # derived constants after in-place parameter edits
        mujoco.mj_resetData(self.model, self.data)
        mujoco.mj_forward(self.model, self.data)
        self._geom_mask = np.zeros(self.model.ngeom, dtype=bool)
        self._geom_mask[np.asarray(self._object_geom_ids(), dtype=int)] = True
        self._init_scene()
        mujoco.mj_forward(self.model, self.data)
        self._initial_state = self.get_state()
        self._initial_frame = self.capture_cloud()
        self.scene_cloud = self.sample_cloud(*self._initial_frame)
        self._outcome_array = np.zeros((self.num_points, 3), dtype=np.float32)
        self._last_action = np.zeros(self.action_dim, dtype=np.float32)
        self._has_outcome = False
        self._attempts_made = 0
        self._last_success = False
        # No privileged entry at reset: under SAME_STEP autoreset a vector env replaces a finished episode's
        # top-level info with the reset's, which must not carry the next episode's hidden value.
        return self._observation(), {"is_success": False, "action_clipped": False, "physics_unstable": False}

    def step(self, action: np.ndarray) -> tuple[dict[str, np.ndarray], float, bool, bool, dict[str, Any]]:
        """Execute one whole attempt; a physics blow-up makes it a failure with a finite observation."""
        if self.data is None:
            raise RuntimeError("call reset() before step()")
        executed, action_clipped = self._validate_action(action)
        is_success, physics_unstable = self._run_attempt(executed)
        self._outcome_array = np.asarray(self._outcome(), dtype=np.float32)
        frame = self.capture_cloud() if self.keeps_state else self._initial_frame
        self.scene_cloud = self.sample_cloud(*frame)
        self._last_action = executed
        self._has_outcome = True
        self._attempts_made += 1
        self._last_success = is_success
        info = self._info(is_success=is_success, action_clipped=action_clipped, physics_unstable=physics_unstable)
        return self._observation(), attempt_reward(is_success), is_success, False, info

    def judge_attempt(self, action: np.ndarray) -> bool:
        """Physics only: would `action` succeed from the current scene? Simulates the attempt exactly as `step()`
        does (same clipping, same physics) but captures no point cloud and leaves the env as it was, so searches
        over many actions (tests, benchmarks, the physical-limit oracle) run at simulation speed."""
        if self.data is None:
            raise RuntimeError("call reset() before judge_attempt()")
        saved_state = self.get_state()
        try:
            is_success, _ = self._run_attempt(self._validate_action(action)[0])
        finally:
            self.set_state(saved_state)
        return is_success

    def _run_attempt(self, executed: np.ndarray) -> tuple[bool, bool]:
        """Simulate one attempt from the scene it starts from and judge it: (is_success, physics_unstable)."""
        if not self.keeps_state:
            self.set_state(self._initial_state)
        pre_attempt_state = self.get_state()
        self.data.warning.number[:] = 0
        try:
            self._execute_attempt(executed.astype(np.float64))
            return bool(self._is_success()), False
        except PhysicsUnstable as error:
            logger.info("attempt ended as a failure: %s", error)
            self.set_state(pre_attempt_state)
            return False, True

    def render(self) -> np.ndarray:
        """(H, W, 3) uint8 RGB frame of the current state from the viewing camera (the model's free camera if the
        task defines no camera named `view_camera_name`). It also draws `cloud_hidden_geom_groups` (the hand).

        After an attempt the frame shows what happened, so that stock `lerobot-eval` videos can be read: a
        magenta sphere at the executed action's point (plus an arrow along its direction for 6-D actions), the
        attempt number in the top-left corner, and a green tint when the attempt succeeded."""
        if self.data is None:
            raise RuntimeError("call reset() before render()")
        if self._view_renderer is None:
            self._view_renderer = mujoco.Renderer(self.model, height=self.view_height_px, width=self.view_width_px)
        camera_id = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_CAMERA, self.view_camera_name)
        self._view_renderer.update_scene(self.data, camera=camera_id, scene_option=self._view_option)
        if self._has_outcome:
            _add_action_marker(self._view_renderer.scene, self._last_action)
        frame = self._view_renderer.render().copy()
        if self._has_outcome:
            if self._last_success:
                frame = (0.7 * frame + 0.3 * np.array(_SUCCESS_TINT_RGB)).astype(np.uint8)
            _draw_number(frame, self._attempts_made)
        return frame

    def close(self) -> None:
        """Free the OpenGL contexts of the point-cloud and viewing renderers."""
        self._close_renderers()
        self.model = None
        self.data = None

    # ------------------------------------------------------------------ helpers for subclasses

    def simulate(self, num_steps: int) -> None:
        """Advance the physics `num_steps` steps, raising `PhysicsUnstable` as soon as the state is untrustworthy
        (NaN/huge qpos, qvel or qacc, a singular mass matrix, a full contact/constraint buffer, a MuJoCo error). The state is checked
        every `stability_check_steps` steps and at the end (MuJoCo's warning counters remember anything between)."""
        remaining = int(num_steps)
        while remaining > 0:
            chunk = min(remaining, self.stability_check_steps)
            self._mj_step(chunk)
            self.check_stable()
            remaining -= chunk

    def check_stable(self) -> None:
        """Raise `PhysicsUnstable` if the current state is not finite, too large, or MuJoCo warned about it."""
        data = self.data
        warnings = data.warning.number[_UNSTABLE_WARNINGS]
        if warnings.any():
            names = [mujoco.mjtWarning(i).name for i, n in zip(_UNSTABLE_WARNINGS, warnings) if n]
            raise PhysicsUnstable(f"MuJoCo warnings {names} at t={data.time:.3f} s")
        # `not (x <= bound)` is also True for NaN.
        if not (
            np.abs(data.qpos).max(initial=0.0) <= self.max_abs_qpos
            and np.abs(data.qvel).max(initial=0.0) <= self.max_abs_qvel
            and np.isfinite(data.qacc).all()
        ):
            raise PhysicsUnstable(f"state out of bounds at t={data.time:.3f} s")

    def move_mocap(
        self,
        body: str | int,
        target_pos_m: np.ndarray,
        speed_m_s: float,
        target_quat: np.ndarray | None = None,
        settle_steps: int = 0,
    ) -> None:
        """Drive a mocap body along a straight line to `target_pos_m` at constant speed (its quaternion
        interpolated to `target_quat` if given), one waypoint per physics step, then simulate `settle_steps`."""
        body_id = body if isinstance(body, int) else self.body_id(body)
        mocap_id = self.model.body_mocapid[body_id]
        if mocap_id < 0:
            raise ValueError(f"body {body!r} is not a mocap body")
        start_pos = self.data.mocap_pos[mocap_id].copy()
        start_quat = self.data.mocap_quat[mocap_id].copy()
        target_pos_m = np.asarray(target_pos_m, dtype=np.float64)
        offset_m = target_pos_m - start_pos
        mocap_pos = self.data.mocap_pos  # a view of the MjData buffer, looked up once rather than every step

        def place(fraction: float) -> None:
            mocap_pos[mocap_id] = start_pos + fraction * offset_m
            if target_quat is not None:
                quat = (1.0 - fraction) * start_quat + fraction * np.asarray(target_quat, dtype=np.float64)
                self.data.mocap_quat[mocap_id] = quat / np.linalg.norm(quat)

        self._sweep(float(np.linalg.norm(offset_m)) / speed_m_s, place)
        self.simulate(settle_steps)

    def move_actuators(
        self, actuator_ids: np.ndarray, target: np.ndarray, speed: float, settle_steps: int = 0,
        stop: Callable[[], bool] | None = None,
    ) -> bool:
        """Drive the setpoints (`data.ctrl`) of the given actuators along a straight line to `target` at constant
        `speed` (ctrl units per second, e.g. m/s for slide position actuators), one waypoint per physics step,
        then simulate `settle_steps`; the ctrl twin of `move_mocap` for hands of finite strength. If `stop()`
        becomes true after a step, the sweep ends there (setpoints left where they were); returns whether it did."""
        ids = np.asarray(actuator_ids, dtype=int)
        start = self.data.ctrl[ids].copy()
        target = np.asarray(target, dtype=np.float64)

        def place(fraction: float) -> None:
            self.data.ctrl[ids] = start + fraction * (target - start)

        stopped = self._sweep(float(np.linalg.norm(target - start)) / speed, place, stop)
        self.simulate(settle_steps)
        return stopped

    def capture_cloud(self) -> tuple[np.ndarray, np.ndarray]:
        """Render the point-cloud cameras now: every visible object point and its geom id (full resolution)."""
        return self._cloud_camera.capture(self.data, self._geom_mask)

    def sample_cloud(self, points: np.ndarray, geom_ids: np.ndarray) -> SampledCloud:
        """Exactly `num_points` points drawn with the env RNG (with replacement only when fewer are visible), plus
        the sensor noise; an object that is not visible at all gives zeros (finite, flagged by geom id -1)."""
        if len(points) == 0:
            logger.warning("no object point is visible; returning a zero cloud")
            return SampledCloud(
                np.zeros((self.num_points, 3), dtype=np.float32), np.full(self.num_points, -1, dtype=np.int32)
            )
        index = self.np_random.choice(len(points), size=self.num_points, replace=len(points) < self.num_points)
        sampled = points[index]
        if self.point_noise_std_m > 0:
            sampled = sampled + self.np_random.normal(0.0, self.point_noise_std_m, size=sampled.shape)
        return SampledCloud(sampled.astype(np.float32), geom_ids[index])

    def get_state(self) -> np.ndarray:
        """Snapshot of the full integration state (positions, velocities, warm start, controls, mocap)."""
        state = np.empty(mujoco.mj_stateSize(self.model, _STATE_SPEC))
        mujoco.mj_getState(self.model, self.data, state, _STATE_SPEC)
        return state

    def set_state(self, state: np.ndarray) -> None:
        """Restore a `get_state` snapshot and recompute the derived quantities (poses, contacts)."""
        mujoco.mj_setState(self.model, self.data, state, _STATE_SPEC)
        mujoco.mj_forward(self.model, self.data)

    def body_id(self, name: str) -> int:
        """Body id by name, failing loudly on a typo."""
        return self._name_to_id(mujoco.mjtObj.mjOBJ_BODY, name)

    def geom_id(self, name: str) -> int:
        """Geom id by name, failing loudly on a typo."""
        return self._name_to_id(mujoco.mjtObj.mjOBJ_GEOM, name)

    def geom_ids_of_bodies(self, *body_names: str) -> np.ndarray:
        """Ids of every geom attached directly to the named bodies (a typical `_object_geom_ids`)."""
        body_ids = [self.body_id(name) for name in body_names]
        return np.flatnonzero(np.isin(self.model.geom_bodyid, body_ids))

    @staticmethod
    def hidden_param_option(options: dict[str, Any]) -> float | None:
        """The `options={"hidden_param": value}` reset convention that fixes the hidden value of an episode
        (a finite number; each task checks its own range)."""
        value = options.get("hidden_param")
        return None if value is None else require_finite('reset option "hidden_param"', value)

    @staticmethod
    def hidden_segment_option(options: dict[str, Any]) -> tuple[int, int] | None:
        """The `options={"hidden_param_segment": (i, n)}` reset convention of the OOD split (the paper's
        "Generalization to OOD Dynamics"): the hidden value comes from segment R_i (1-based) of the prior range cut
        into n equal, ordered segments. Only tasks with `supports_hidden_segments` read it."""
        value = options.get("hidden_param_segment")
        if value is None:
            return None
        try:
            index, count = (int(v) for v in value)
        except (TypeError, ValueError):
            raise ValueError(f'reset option "hidden_param_segment": expected (i, n) with 1 <= i <= n, got {value!r}')
        if not 1 <= index <= count:
            raise ValueError(f'reset option "hidden_param_segment": expected (i, n) with 1 <= i <= n, got {value!r}')
        if options.get("hidden_param") is not None:
            raise ValueError('reset options "hidden_param" and "hidden_param_segment" both given: the first fixes '
                             "the hidden value, the second draws it from a segment; give one")
        return index, count

    @classmethod
    def hidden_value_in_segment(cls, options: dict[str, Any], drawn: float, low: float, high: float) -> float:
        """`drawn` (uniform on [low, high], from the env's seeded generator) mapped affinely into the segment the
        reset options ask for, or `drawn` itself without one: a seed keeps its visible scene in every segment."""
        segment = cls.hidden_segment_option(options)
        if segment is None:
            return drawn
        index, count = segment
        width = (high - low) / count
        return low + width * (index - 1) + (drawn - low) / count

    # ------------------------------------------------------------------ internals

    def _sweep(
        self, duration_s: float, place: Callable[[float], None], stop: Callable[[], bool] | None = None
    ) -> bool:
        """Call `place(fraction)` for fraction in (0, 1] before each physics step over `duration_s` (>= 1 step),
        with the same stability checks as `simulate`; end early (returning True) once `stop()` is true."""
        num_steps = max(1, math.ceil(duration_s / self.model.opt.timestep))
        for k in range(1, num_steps + 1):
            place(k / num_steps)
            self._mj_step(1)
            stopped = stop is not None and stop()
            if stopped or k % self.stability_check_steps == 0 or k == num_steps:
                self.check_stable()
            if stopped:
                return True
        return False

    def simulate_until_rest(
        self, speed: Callable[[], float], rest_speed: float, max_duration_s: float, check_steps: int = 5,
        consecutive_checks: int = 2,
    ) -> bool:
        """Simulate until `speed()` stays below `rest_speed` at `consecutive_checks` checks `check_steps` physics
        steps apart, or `max_duration_s` passed; return whether the part came to rest (success is judged at rest)."""
        at_rest = 0
        for _ in range(max(1, math.ceil(max_duration_s / (self.model.opt.timestep * check_steps)))):
            self.simulate(check_steps)
            at_rest = at_rest + 1 if speed() < rest_speed else 0
            if at_rest >= consecutive_checks:
                return True
        return False

    def _mj_step(self, num_steps: int) -> None:
        try:
            mujoco.mj_step(self.model, self.data, nstep=num_steps)
        except mujoco.FatalError as error:
            raise PhysicsUnstable(f"MuJoCo error: {error}") from error

    def _validate_action(self, action: np.ndarray) -> tuple[np.ndarray, bool]:
        action = np.asarray(action, dtype=np.float32)
        if action.shape != (self.action_dim,):
            raise ValueError(f"action must have shape ({self.action_dim},), got {action.shape}")
        if np.isnan(action).any():
            raise ValueError(f"action contains NaN: {action}")
        if np.isinf(action).any():
            raise ValueError(f"action contains inf: {action}")
        clipped = np.clip(action, self.action_space.low, self.action_space.high)
        was_clipped = bool((clipped != action).any())
        repaired, was_repaired = self._repair_action(clipped)
        return np.asarray(repaired, dtype=np.float32), was_clipped or was_repaired

    def _observation(self) -> dict[str, np.ndarray]:
        return {
            "environment_state": np.stack([self.scene_cloud.points, self._outcome_array]).astype(np.float32),
            "agent_pos": np.append(self._last_action, np.float32(self._has_outcome)).astype(np.float32),
        }

    def _info(self, is_success: bool, action_clipped: bool, physics_unstable: bool) -> dict[str, Any]:
        # "privileged" is ground truth for datasets, probes and plots; it must never be given to a policy.
        return {
            "is_success": bool(is_success),
            "action_clipped": bool(action_clipped),
            "physics_unstable": bool(physics_unstable),
            "privileged": {"hidden_param": float(self.hidden_param)},
        }

    def _name_to_id(self, kind: mujoco.mjtObj, name: str) -> int:
        index = mujoco.mj_name2id(self.model, kind, name)
        if index < 0:
            raise ValueError(f"no {kind.name[6:].lower()} named {name!r} in the model")
        return index

    def _close_renderers(self) -> None:
        if self._cloud_camera is not None:
            self._cloud_camera.close()
            self._cloud_camera = None
        if self._view_renderer is not None:
            self._view_renderer.close()
            self._view_renderer = None


_MARKER_RGBA = (1.0, 0.1, 0.9, 1.0)
_MARKER_RADIUS_M = 0.02
_ARROW_LENGTH_M = 0.12
_SUCCESS_TINT_RGB = (40, 220, 60)
# 3 x 5 bitmaps of the digits (rows top to bottom, "1" = lit), for the attempt number drawn by render().
_DIGITS = ("111101101101111", "010110010010111", "111001111100111", "111001111001111", "101101111001001",
           "111100111001111", "111100111101111", "111001001001001", "111101111101111", "111101111001111")


def _add_action_marker(scene: mujoco.MjvScene, action: np.ndarray) -> None:
    """Append a sphere at `action[:3]` (and, for 6-D actions, an arrow along `action[3:6]`) to a built scene."""
    point = np.asarray(action[:3], dtype=np.float64)
    geoms = [(mujoco.mjtGeom.mjGEOM_SPHERE, None)]
    if len(action) >= 6:
        geoms.append((mujoco.mjtGeom.mjGEOM_ARROW, point + _ARROW_LENGTH_M * np.asarray(action[3:6], np.float64)))
    for geom_type, end in geoms:
        if scene.ngeom >= scene.maxgeom:
            return
        geom = scene.geoms[scene.ngeom]
        mujoco.mjv_initGeom(geom, geom_type, np.array([_MARKER_RADIUS_M, 0.0, 0.0]), point, np.eye(3).ravel(),
                            np.array(_MARKER_RGBA, dtype=np.float32))
        if end is not None:
            mujoco.mjv_connector(geom, geom_type, 0.4 * _MARKER_RADIUS_M, point, end)
        scene.ngeom += 1


def _draw_number(frame: np.ndarray, number: int, scale_px: int = 5, margin_px: int = 8) -> None:
    """Draw `number` in white on a dark box in the frame's top-left corner (in place)."""
    digits = str(number)
    width_px = len(digits) * 4 * scale_px
    frame[margin_px - 2 : margin_px + 5 * scale_px + 2, margin_px - 2 : margin_px + width_px + 1] = 30
    for index, digit in enumerate(digits):
        glyph = np.array([c == "1" for c in _DIGITS[int(digit)]]).reshape(5, 3)
        pixels = np.kron(glyph, np.ones((scale_px, scale_px), dtype=bool))
        left = margin_px + index * 4 * scale_px
        region = frame[margin_px : margin_px + 5 * scale_px, left : left + 3 * scale_px]
        region[pixels[: region.shape[0], : region.shape[1]]] = 255
