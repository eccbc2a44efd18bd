"""Shared base of the RLBench-like robosuite tasks (Panda on a table, objects from MJCF primitives): the task
interface. The Panda model and its servo tuning are in :mod:`.physics`, the control step in :mod:`.servo`.

Interface (the RLingua paper's RLBench setting)
-----------------------------------------------
* **Action** (7-D, each entry in ``[-1, 1]``): ``[dx, dy, dz, droll, dpitch, dyaw, gripper]``.
  ``a[:3] * 0.05`` m is the grip-site displacement, ``a[3:6] * 0.15`` rad the change of the grip site's
  Euler angles (extrinsic x-y-z, see :mod:`._math`), ``a[6] >= 0`` opens the gripper, ``< 0`` closes it.
  The target pose is taken relative to the *measured* grip-site pose (as RLBench's delta EE mode does):
  ``p* = p + dp`` (clipped to the workspace box x in [-0.38, 0.30], y in [-0.38, 0.38], z in
  [0.01, 0.50] m relative to the table-top centre), ``R* = euler_to_mat(euler(R) + d_euler)``.
* **Observation**: grip-site position, grip-site Euler angles, ``gripper_open`` (the commanded state,
  1.0 open / 0.0 closed), then position and Euler angles of every task object; named fields are
  available through :attr:`RLBenchLikeTask.observation_fields` and the flat vector through
  :meth:`RLBenchLikeTask.flat_observation`. The gripper's *roll* is reported in ``[0, 2*pi)`` (pointing
  down means roll ~ pi, so the value does not jump between +pi and -pi); every other angle is in
  ``(-pi, pi]``. Both are valid Euler angles of the same rotation.
* **Reward** 1.0 when :meth:`_check_success` holds, else 0.0; the episode terminates on success and is
  truncated at a fixed per-task horizon.

Resets use robosuite's soft reset (``hard_reset=False``: the model is compiled once, so object sizes
are fixed at build time) plus per-task pose sampling and a 0.04 s settle: ~2 ms.
"""
from __future__ import annotations

import logging
from collections import OrderedDict
from typing import Sequence

import mujoco
import numpy as np

# robosuite logs five warnings and an INFO line on import and env construction (missing private
# macros, optional robot packages): keep them out of every run's console.
logging.getLogger("robosuite_logs").addFilter(lambda record: record.levelno >= logging.ERROR)

from robosuite.environments.manipulation.manipulation_env import ManipulationEnv  # noqa: E402

from ._math import TWO_PI, mat_to_euler  # noqa: E402
from .physics import TABLE_TOP_Z, PandaServoModel  # noqa: E402
from .servo import ServoIKControl  # noqa: E402


class RLBenchLikeTask(ServoIKControl, PandaServoModel, ManipulationEnv):
    """Base robosuite env of the RLBench-like tasks; subclasses add fixtures, sampling and success.

    Subclass hooks:

    * ``task_name``, ``horizon_default`` (class attributes), ``observed_objects``: tuple of
      ``(field_prefix, kind, mjcf_name)`` with ``kind`` in ``{"body", "site"}`` (in observation order).
    * :meth:`_fixture_xml` -> list of MJCF ``<body>`` strings added to the worldbody (names must be
      unique; free objects carry a ``<freejoint>``).
    * :meth:`_sample_task` (poses for a new episode, from ``self.rng``), :meth:`_check_success`.
    * optionally :meth:`_task_references` (cache ids after the sim is built).

    Args:
        seed: seeds ``self.rng`` (all randomization).
        horizon: episode length in env steps (default: the task's ``horizon_default``).
        control_period: simulated seconds per env step (default 0.2 s, 100 physics substeps); shorter
            periods run faster but cannot move 0.05 m within the Panda's torque limits.
        settle_time: simulated seconds of physics after the layout is sampled at reset.
    """

    task_name = "base"
    horizon_default = 100
    observed_objects: Sequence[tuple] = ()
    #: grip-site workspace relative to the table-top centre: (low, high)
    workspace = (np.array([-0.38, -0.38, 0.01]), np.array([0.30, 0.38, 0.50]))
    def __init__(self, seed=None, horizon=None, control_period=0.2, settle_time=0.04, **kwargs):
        self.control_period = float(control_period)
        self.settle_time = float(settle_time)
        self.table_full_size = (0.8, 0.8, 0.05)
        self.table_offset = np.array((0.0, 0.0, TABLE_TOP_Z))
        self._gripper_open_cmd = True
        kwargs.setdefault("robots", "Panda")
        kwargs.setdefault("initialization_noise", None)
        for key, value in dict(
            has_renderer=False,
            has_offscreen_renderer=False,
            use_camera_obs=False,
            hard_reset=False,
            ignore_done=True,
        ).items():
            kwargs.setdefault(key, value)
        super().__init__(
            horizon=int(horizon or self.horizon_default),
            control_freq=1.0 / self.control_period,
            seed=seed,
            **kwargs,
        )

    # ------------------------------------------------------------------ references / observables
    def _setup_references(self):
        super()._setup_references()
        m = self.sim.model._model
        self._obs_ids = []
        for prefix, kind, name in self.observed_objects:
            obj = mujoco.mjtObj.mjOBJ_BODY if kind == "body" else mujoco.mjtObj.mjOBJ_SITE
            idx = mujoco.mj_name2id(m, obj, name)
            if idx < 0:
                raise KeyError(f"{self.task_name}: no {kind} named {name!r} in the model")
            self._obs_ids.append((kind, idx))
        self._task_references()

    def _task_references(self):
        pass

    def _setup_observables(self):
        # robosuite's observable machinery is bypassed (it costs time on every substep)
        return OrderedDict()

    @classmethod
    def field_sizes(cls) -> "OrderedDict[str, int]":
        """Field name -> size, in the order of the flat observation vector."""
        fields = OrderedDict(gripper_position=3, gripper_euler=3, gripper_open=1)
        for prefix, _, _ in cls.observed_objects:
            fields[f"{prefix}_position"] = 3
            fields[f"{prefix}_euler"] = 3
        return fields

    @property
    def observation_fields(self) -> "OrderedDict[str, int]":
        return self.field_sizes()

    @property
    def observation_dim(self) -> int:
        return sum(self.observation_fields.values())

    # ------------------------------------------------------------------ poses
    @property
    def mj_model(self):
        return self.sim.model._model

    @property
    def mj_data(self):
        return self.sim.data._data

    def grip_pose(self):
        d = self.mj_data
        return d.site_xpos[self._grip_site].copy(), d.site_xmat[self._grip_site].reshape(3, 3).copy()

    def gripper_euler(self) -> np.ndarray:
        eul = mat_to_euler(self.mj_data.site_xmat[self._grip_site].reshape(3, 3))
        eul[0] = eul[0] % TWO_PI
        return eul

    def object_pose(self, i: int):
        d = self.mj_data
        kind, idx = self._obs_ids[i]
        if kind == "body":
            return d.xpos[idx].copy(), d.xmat[idx].reshape(3, 3).copy()
        return d.site_xpos[idx].copy(), d.site_xmat[idx].reshape(3, 3).copy()

    def flat_observation(self) -> np.ndarray:
        d = self.mj_data
        parts = [d.site_xpos[self._grip_site], self.gripper_euler(), [1.0 if self._gripper_open_cmd else 0.0]]
        for kind, idx in self._obs_ids:
            if kind == "body":
                parts += [d.xpos[idx], mat_to_euler(d.xmat[idx])]
            else:
                parts += [d.site_xpos[idx], mat_to_euler(d.site_xmat[idx])]
        return np.concatenate(parts).astype(np.float32)

    def named_observation(self) -> "OrderedDict[str, np.ndarray]":
        flat = self.flat_observation()
        out, i = OrderedDict(), 0
        for name, size in self.observation_fields.items():
            out[name] = flat[i : i + size]
            i += size
        return out

    def finger_width(self) -> float:
        q = self.mj_data.qpos[self._finger_qadr]
        return float(q[0] - q[1])

    # ------------------------------------------------------------------ reset
    def _sample_task(self):
        """Place fixtures/objects for a new episode (use ``self.rng``)."""

    def _reset_internal(self):
        super()._reset_internal()
        self._gripper_open_cmd = True
        self._sample_task()

    def reset(self):
        super().reset()
        d, m = self.mj_data, self.mj_model
        d.ctrl[self._arm_act] = d.qpos[self._arm_qadr]
        self._set_fingers(True)
        mujoco.mj_forward(m, d)
        n = int(round(self.settle_time / m.opt.timestep))
        if n > 0:
            mujoco.mj_step(m, d, nstep=n)
            mujoco.mj_forward(m, d)
        self.timestep = 0
        self.done = False
        return self.flat_observation()

    def step(self, action):
        """robosuite-style step: ``(flat_obs, reward, done, info)``."""
        self.apply_action(action)
        success = bool(self._check_success())
        truncated = self.timestep >= self.horizon
        info = {"success": success, "truncated": truncated and not success}
        return self.flat_observation(), float(success), success or truncated, info

    def reward(self, action=None):
        return float(self._check_success())

    def _check_success(self) -> bool:
        return False

    # ------------------------------------------------------------------ helpers for subclasses
    def set_fixture_pose(self, body_name: str, pos, quat_wxyz):
        """Move a fixed (jointless) body; takes effect at the next forward/step."""
        b = mujoco.mj_name2id(self.mj_model, mujoco.mjtObj.mjOBJ_BODY, body_name)
        self.mj_model.body_pos[b] = pos
        self.mj_model.body_quat[b] = quat_wxyz

    def set_free_pose(self, joint_name: str, pos, quat_wxyz):
        m, d = self.mj_model, self.mj_data
        j = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, joint_name)
        adr, vadr = m.jnt_qposadr[j], m.jnt_dofadr[j]
        d.qpos[adr : adr + 3] = pos
        d.qpos[adr + 3 : adr + 7] = quat_wxyz
        d.qvel[vadr : vadr + 6] = 0.0

    def joint_qpos(self, joint_name: str) -> float:
        m = self.mj_model
        j = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, joint_name)
        return float(self.mj_data.qpos[m.jnt_qposadr[j]])

    def set_joint_qpos(self, joint_name: str, value: float):
        m = self.mj_model
        j = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, joint_name)
        self.mj_data.qpos[m.jnt_qposadr[j]] = value
        self.mj_data.qvel[m.jnt_dofadr[j]] = 0.0

    def body_id(self, name: str) -> int:
        return mujoco.mj_name2id(self.mj_model, mujoco.mjtObj.mjOBJ_BODY, name)

    def geom_ids(self, prefix: str) -> set:
        m = self.mj_model
        return {g for g in range(m.ngeom) if (mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g) or "").startswith(prefix)}

    def contact_between(self, geoms_a: set, geoms_b: set) -> bool:
        d = self.mj_data
        for i in range(d.ncon):
            c = d.contact[i]
            if (c.geom1 in geoms_a and c.geom2 in geoms_b) or (c.geom2 in geoms_a and c.geom1 in geoms_b):
                return True
        return False

    def gripper_geoms(self) -> set:
        return self.geom_ids("gripper0_")

    def grasped(self, geoms: set) -> bool:
        """True when both fingers touch ``geoms`` (the object is held between them)."""
        if not hasattr(self, "_finger_geom_sets"):
            self._finger_geom_sets = (self.geom_ids("gripper0_right_finger1"), self.geom_ids("gripper0_right_finger2"))
        return self.contact_between(geoms, self._finger_geom_sets[0]) and self.contact_between(geoms, self._finger_geom_sets[1])


def sample_positions(rng, ranges, min_dist, fixed=(), tries=200):
    """Draw one ``(x, y)`` per ``ranges`` entry (``((x0, x1), (y0, y1))``, table frame) such that all
    pairs, and each against the ``fixed`` points, are at least ``min_dist`` apart (a scalar or a
    symmetric matrix of pair distances)."""
    n = len(ranges)
    md = np.full((n, n), float(min_dist)) if np.isscalar(min_dist) else np.asarray(min_dist, dtype=float)
    for _ in range(tries):
        pts = [np.array([rng.uniform(*rx), rng.uniform(*ry)]) for rx, ry in ranges]
        ok = all(np.linalg.norm(pts[i] - pts[j]) >= md[i, j] for i in range(n) for j in range(i + 1, n))
        ok = ok and all(np.linalg.norm(p - np.asarray(f)) >= md.min() for p in pts for f in fixed)
        if ok:
            return pts
    raise RuntimeError("could not find a non-overlapping layout")
