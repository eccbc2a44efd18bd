"""The Panda model of the RLBench-like tasks: robosuite's Panda and MuJoCo physics, re-tuned for accurate
position servoing (used by :class:`~.base.RLBenchLikeTask`).

Model changes that make this accurate: gravity compensation of the robot bodies is set in the MJCF
(``gravcomp="1"``; setting ``body_gravcomp`` after compilation is silently ignored because MuJoCo
decides at compile time whether any body needs it), arm armature 0.1 and damping 1 (MuJoCo
Menagerie's Panda), robosuite's placeholder inertias of the hand/fingers/link 7 capped at a 7 cm
radius of gyration (robosuite gives a 0.3 kg hand 0.09 kg m^2), Euler integration (stable with these
gains; ``implicitfast`` cost 50% more per substep). Measured: a full command moves the grip site
0.046-0.052 m per axis with < 3 mm off-axis motion, or rotates it 0.145-0.156 rad about the commanded
Euler axis, and the arm ends each step nearly at rest (|qdot| < 0.05 rad/s). Contacts stay fully
dynamic (the arm is not teleported). The fingers are driven fully open / closed by their position
actuators (20 N each); robosuite's finger armature (1.0) and damping (100) are reduced to 0.1 / 20 so
a close completes in ~0.05 s, early in the step that commands it.
"""
from __future__ import annotations

import xml.etree.ElementTree as ET

import mujoco
import numpy as np
from robosuite.models.arenas import TableArena
from robosuite.models.tasks import ManipulationTask

_ARM_JOINTS = tuple(f"robot0_joint{i}" for i in range(1, 8))
_ARM_ACTUATORS = tuple(f"robot0_torq_j{i}" for i in range(1, 8))
_FINGER_ACTUATORS = ("gripper0_right_gripper_finger_joint1", "gripper0_right_gripper_finger_joint2")
_FINGER_JOINTS = ("gripper0_right_finger_joint1", "gripper0_right_finger_joint2")
_GRIP_SITE = "gripper0_right_grip_site"

# joint position servo (MuJoCo Menagerie's Panda gains), robosuite's torque limits
_KP = np.array([4500.0, 4500.0, 3500.0, 3500.0, 2000.0, 2000.0, 2000.0])
_ARMATURE = 0.1
_JOINT_DAMPING = 1.0

#: height of the table top (m, world frame)
TABLE_TOP_Z = 0.8


class PandaServoModel:
    """Mixin of :class:`~.base.RLBenchLikeTask`: builds the scene (table arena, the task's fixtures, the
    Panda with gravity compensation in the MJCF) and re-parametrises the arm's torque motors as joint
    position servos (see the module docstring)."""

    #: servo tuning (see :mod:`.servo`)
    servo_kp_scale = 2.0
    servo_zeta = 1.0
    torque_scale = 1.0
    move_fraction = 0.8
    track_chunks = 10
    accel_feedforward = 1.0
    ik_damping = 0.01

    def _fixture_xml(self) -> list[str]:
        return []

    def _load_model(self):
        super()._load_model()
        xpos = self.robots[0].robot_model.base_xpos_offset["table"](self.table_full_size[0])
        self.robots[0].robot_model.set_base_xpos(xpos)
        arena = TableArena(
            table_full_size=self.table_full_size,
            table_friction=(1.0, 5e-3, 1e-4),
            table_offset=self.table_offset,
        )
        arena.set_origin([0, 0, 0])
        self.model = ManipulationTask(
            mujoco_arena=arena,
            mujoco_robots=[robot.robot_model for robot in self.robots],
        )
        for xml in self._fixture_xml():
            self.model.worldbody.append(ET.fromstring(xml))
        # gravity compensation of the robot must be in the MJCF: MuJoCo decides at compile time whether
        # any body needs it (``ngravcomp``), so setting ``body_gravcomp`` afterwards has no effect
        for b in self.model.worldbody.iter("body"):
            if b.get("name", "").startswith(("robot0_", "gripper0_")):
                b.set("gravcomp", "1")

    def _initialize_sim(self, xml_string=None):
        super()._initialize_sim(xml_string)
        self._configure_physics()

    def _configure_physics(self):
        m = self.sim.model._model
        m.opt.integrator = mujoco.mjtIntegrator.mjINT_EULER
        name2id = lambda kind, n: mujoco.mj_name2id(m, kind, n)  # noqa: E731
        jids = [name2id(mujoco.mjtObj.mjOBJ_JOINT, n) for n in _ARM_JOINTS]
        self._arm_qadr = np.array([m.jnt_qposadr[j] for j in jids])
        self._arm_dadr = np.array([m.jnt_dofadr[j] for j in jids])
        self._arm_range = np.array([m.jnt_range[j] for j in jids])
        self._arm_act = np.array([name2id(mujoco.mjtObj.mjOBJ_ACTUATOR, n) for n in _ARM_ACTUATORS])
        self._finger_act = np.array([name2id(mujoco.mjtObj.mjOBJ_ACTUATOR, n) for n in _FINGER_ACTUATORS])
        fj = [name2id(mujoco.mjtObj.mjOBJ_JOINT, n) for n in _FINGER_JOINTS]
        self._finger_qadr = np.array([m.jnt_qposadr[j] for j in fj])
        self._grip_site = name2id(mujoco.mjtObj.mjOBJ_SITE, _GRIP_SITE)
        if min(self._arm_act.min(), self._finger_act.min(), self._grip_site, min(jids)) < 0:
            raise RuntimeError("robosuite Panda model names changed; cannot configure the joint servos")
        for i, a in enumerate(self._arm_act):
            m.dof_armature[self._arm_dadr[i]] = _ARMATURE
            m.dof_damping[self._arm_dadr[i]] = _JOINT_DAMPING
        if m.ngravcomp == 0:
            raise RuntimeError("the robot bodies lost their gravcomp attribute")
        # robosuite's distal Panda bodies carry placeholder inertias (e.g. 0.09 kg m^2 for a 0.3 kg hand,
        # ~30x a solid body of that size), which makes the wrist sluggish under its 12 N m limit; cap them
        # at a 7 cm radius of gyration
        for b in range(m.nbody):
            name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, b) or ""
            if name in ("robot0_link7", "robot0_right_hand") or name.startswith("gripper0_"):
                m.body_inertia[b] = np.minimum(m.body_inertia[b], m.body_mass[b] * 0.07**2)
        # joint inertia at the home posture -> damping for the requested damping ratio
        scratch = mujoco.MjData(m)
        scratch.qpos[self._arm_qadr] = self.robots[0].init_qpos
        mujoco.mj_forward(m, scratch)
        full = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, full, scratch.qM)
        inertia = np.diag(full)[self._arm_dadr]
        kp = _KP * self.servo_kp_scale
        kv = 2.0 * self.servo_zeta * np.sqrt(kp * inertia)
        self._kv_over_kp = kv / kp
        self._kp = kp
        self._full_m = np.zeros((m.nv, m.nv))
        for i, a in enumerate(self._arm_act):
            torque = float(abs(m.actuator_ctrlrange[a][1])) if m.actuator_gaintype[a] == 0 and m.actuator_biastype[a] == 0 else float(m.actuator_forcerange[a][1])
            m.actuator_gaintype[a] = mujoco.mjtGain.mjGAIN_FIXED
            m.actuator_gainprm[a, :] = 0.0
            m.actuator_gainprm[a, 0] = kp[i]
            m.actuator_biastype[a] = mujoco.mjtBias.mjBIAS_AFFINE
            m.actuator_biasprm[a, :] = 0.0
            m.actuator_biasprm[a, 1] = -kp[i]
            m.actuator_biasprm[a, 2] = -kv[i]
            m.actuator_ctrllimited[a] = 0  # ctrl carries a velocity feed-forward offset
            m.actuator_forcerange[a] = (-torque * self.torque_scale, torque * self.torque_scale)
            m.actuator_forcelimited[a] = 1
        self._torque_budget = 0.85 * np.abs(m.actuator_forcerange[self._arm_act, 1])
        # fingers: robosuite gives each finger slide 1.0 kg of armature and 100 N s/m of damping, so a
        # close takes ~0.25 s; use 0.1 kg / 20 N s/m (critically damped under the kp=1000 servo): the
        # fingers now close within ~0.05 s, early in the step that commands it
        for name in _FINGER_JOINTS:
            dof = m.jnt_dofadr[name2id(mujoco.mjtObj.mjOBJ_JOINT, name)]
            m.dof_armature[dof] = 0.1
            m.dof_damping[dof] = 20.0
        # fingers: allow a target beyond "closed" so the grip force saturates at the 20 N limit
        m.actuator_ctrlrange[self._finger_act[0]] = (-0.02, 0.04)
        m.actuator_ctrlrange[self._finger_act[1]] = (-0.04, 0.02)
        self._ik_data = mujoco.MjData(m)
        self._jacp = np.zeros((3, m.nv))
        self._jacr = np.zeros((3, m.nv))
        self._home_q = np.array(self.robots[0].init_qpos, dtype=np.float64)
        self._n_substeps = max(1, int(round(self.control_period / m.opt.timestep)))
        lo, hi = self.workspace
        self._ws_low = self.table_offset + lo
        self._ws_high = self.table_offset + hi
