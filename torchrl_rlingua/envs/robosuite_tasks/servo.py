"""One env step of the RLBench-like tasks: a damped-least-squares IK target, tracked by MuJoCo's joint servos.

Control path (why it is fast and why a full command really moves 0.05 m)
-----------------------------------------------------------------------
robosuite's OSC controller runs ~100 lines of Python on every 2 ms physics substep, and at its default
20 Hz a full 0.05 m command moves the hand only ~0.012 m. Here the robot keeps robosuite's Panda model
and MuJoCo physics, but one env step (``control_period`` = 0.2 s of simulated time, 100 substeps):

1. solves a damped-least-squares IK for the target grip-site pose once (3 Jacobian iterations on a
   scratch ``MjData``, damping 0.01, a small null-space pull to the home posture, joint-limit
   clipping);
2. lets MuJoCo's own **joint position servos** track a rest-to-rest joint trajectory to that
   solution (constant acceleration then deceleration over the first 80% of the period, plus a term
   that absorbs any initial velocity). The Panda's torque motors are re-parametrised in the compiled
   model as position actuators (``kp`` = 9000/7000/4000 N m/rad, ``kv`` re-tuned every step from the
   current joint inertia for critical damping, robosuite's 80/12 N m torque limits kept); the
   reference is fed forward (``ctrl = q* + (kv v* + M a*) / kp``) and updated in 10
   ``mj_step(nstep=10)`` C calls, so no Python runs per substep. If the profile would need more than
   85% of a motor's torque, the step's motion is shortened instead (the arm ends short rather than
   saturating and overshooting).
"""
from __future__ import annotations

import mujoco
import numpy as np

from ._math import euler_to_mat, mat_to_euler, rotation_vector
from .registration import POSITION_STEP_M, ROTATION_STEP_RAD


class ServoIKControl:
    """Mixin of :class:`~.base.RLBenchLikeTask`: the paper's 7-D delta action applied through IK and the
    joint servos configured by :class:`~.physics.PandaServoModel`."""

    def _set_fingers(self, open_: bool):
        self._gripper_open_cmd = bool(open_)
        d = self.mj_data
        if open_:
            d.ctrl[self._finger_act] = (0.04, -0.04)
        else:
            d.ctrl[self._finger_act] = (-0.02, 0.02)

    def solve_ik(self, target_pos, target_mat, iters: int = 3, damping: float = 0.05) -> np.ndarray:
        """Joint positions that put the grip site at ``target_pos``/``target_mat`` (DLS, from the current q)."""
        m, d, k = self.mj_model, self.mj_data, self._ik_data
        k.qpos[:] = d.qpos
        q = d.qpos[self._arm_qadr].copy()
        cols = self._arm_dadr
        lam2 = damping * damping
        for _ in range(iters):
            k.qpos[self._arm_qadr] = q
            mujoco.mj_kinematics(m, k)
            mujoco.mj_comPos(m, k)
            pos = k.site_xpos[self._grip_site]
            mat = k.site_xmat[self._grip_site].reshape(3, 3)
            err = np.concatenate([target_pos - pos, rotation_vector(target_mat @ mat.T)])
            mujoco.mj_jacSite(m, k, self._jacp, self._jacr, self._grip_site)
            jac = np.vstack([self._jacp[:, cols], self._jacr[:, cols]])
            jjt = jac @ jac.T
            jjt[np.diag_indices(6)] += lam2
            dq = jac.T @ np.linalg.solve(jjt, err)
            # null-space pull towards the home posture (keeps the elbow from drifting)
            null = 0.05 * (self._home_q - q)
            null -= jac.T @ np.linalg.solve(jjt, jac @ null)
            q = np.clip(q + dq + null, self._arm_range[:, 0] + 1e-3, self._arm_range[:, 1] - 1e-3)
        return q

    def apply_action(self, action):
        """Run one env step of the paper's 7-D action (no reward/termination logic)."""
        a = np.clip(np.asarray(action, dtype=np.float64).reshape(-1), -1.0, 1.0)
        if a.shape[0] != 7:
            raise ValueError(f"expected a 7-D action, got shape {np.shape(action)}")
        m, d = self.mj_model, self.mj_data
        pos, mat = self.grip_pose()
        target_pos = np.clip(pos + a[:3] * POSITION_STEP_M, self._ws_low, self._ws_high)
        target_mat = euler_to_mat(mat_to_euler(mat) + a[3:6] * ROTATION_STEP_RAD)
        q0 = d.qpos[self._arm_qadr].copy()
        q_goal = self.solve_ik(target_pos, target_mat, damping=self.ik_damping)
        self._set_fingers(a[6] >= 0.0)
        self._track(q0, q_goal)
        mujoco.mj_forward(m, d)  # so site/body poses match the final qpos exactly
        self.timestep += 1
        self.cur_time += self.control_period

    def _track(self, q0, q_goal):
        """Servo the arm from ``q0`` to ``q_goal`` along an accelerate/decelerate profile with feed-forward.

        The position servo's force is ``kp*(ctrl - q) - kv*qdot``. Writing
        ``ctrl = q*(t) + (kv * v*(t) + [M a*(t)]) / kp`` makes it ``kp*(q* - q) + kv*(v* - qdot) + M a*``
        (PD tracking with velocity and inertial feed-forward; gravity is compensated by the model).
        ``kv`` is re-tuned each step from the current joint inertia for the damping ratio
        ``servo_zeta``. ``ctrl`` is updated once per chunk of substeps.
        """
        m, d = self.mj_model, self.mj_data
        n, T = self._n_substeps, self.control_period
        dt = m.opt.timestep
        dadr = self._arm_dadr
        v0 = d.qvel[dadr].copy()
        mujoco.mj_fullM(m, self._full_m, d.qM)
        inertia = self._full_m[np.ix_(dadr, dadr)]
        kv = 2.0 * self.servo_zeta * np.sqrt(self._kp * np.diag(inertia))
        m.actuator_biasprm[self._arm_act, 2] = -kv
        kv_over_kp = kv / self._kp
        t_move = self.move_fraction * T
        # if the profile's peak inertial torque would exceed the motor limits, shorten the move (the
        # arm then ends short of the target instead of saturating and overshooting)
        need = np.abs(inertia @ ((q_goal - q0) * (4.0 / t_move**2) - v0 * (4.0 / t_move)))
        ratio = float(np.max(need / self._torque_budget))
        self.last_motion_scale = 1.0
        if ratio > 1.0:
            q_goal = q0 + (q_goal - q0) / ratio
            self.last_motion_scale = 1.0 / ratio
        done = 0
        for c in range(self.track_chunks):
            upto = int(round((c + 1) * n / self.track_chunks))
            k = upto - done
            if k <= 0:
                continue
            tm = (done + 0.5 * k) * dt
            if tm < t_move:
                # constant acceleration then constant deceleration (peak |a| = 4 dq / t_move^2, the
                # least for a rest-to-rest move), plus a Hermite term that absorbs the initial velocity
                s = tm / t_move
                if s < 0.5:
                    f, df, ddf = 2 * s * s, 4 * s, 4.0
                else:
                    f, df, ddf = 1 - 2 * (1 - s) ** 2, 4 * (1 - s), -4.0
                g, dg, ddg = s - 2 * s * s + s ** 3, 1 - 4 * s + 3 * s * s, -4 + 6 * s
                dq = q_goal - q0
                pos = q0 + dq * f + v0 * (t_move * g)
                vel = dq * (df / t_move) + v0 * dg
                acc = dq * (ddf / t_move ** 2) + v0 * (ddg / t_move)
                d.ctrl[self._arm_act] = pos + kv_over_kp * vel + (inertia @ acc) * self.accel_feedforward / self._kp
            else:
                d.ctrl[self._arm_act] = q_goal
            mujoco.mj_step(m, d, nstep=k)
            done = upto
