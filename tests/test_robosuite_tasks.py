"""Tests of the RLBench-like robosuite tasks and their rule-based controllers.

Runs in well under 3 minutes on 2 CPU cores: one env per task is built once per module and reused.
"""
from __future__ import annotations

import importlib

import numpy as np
import pytest

pytest.importorskip("robosuite")

from torchrl_rlingua.controllers.rlbench import RLBENCH_CONTROLLERS  # noqa: E402
from torchrl_rlingua.controllers.rlbench.primitives import (  # noqa: E402
    euler_to_quaternion,
    get_action,
    is_close,
    normalize_euler_angle,
)
from torchrl_rlingua.envs.robosuite_tasks import (  # noqa: E402
    RLBENCH_ACTION_LAYOUT,
    RLBENCH_GYM_ENVS,
    RLBENCH_LIKE_TASKS,
    RLBENCH_OBSERVATION_LAYOUTS,
    RLBENCH_TASK_CLASSES,
    make_gym_env,
    make_rlbench_like_env,
)
from torchrl_rlingua.envs.robosuite_tasks._math import (  # noqa: E402
    euler_to_mat,
    euler_to_quat_wxyz,
    mat_to_euler,
    quat_wxyz_to_mat,
    rotation_angle_between,
)

IMPLEMENTED = [t for t in RLBENCH_LIKE_TASKS if t in RLBENCH_TASK_CLASSES]
_ENVS: dict = {}


def env_for(task):
    if task not in _ENVS:
        _ENVS[task] = make_gym_env(task, seed=0)
    return _ENVS[task]


def run_episode(env, task, seed, policy):
    layout = RLBENCH_OBSERVATION_LAYOUTS[task]
    obs, info = env.reset(seed=seed)
    rng = np.random.default_rng(10_000 + seed)
    while True:
        if policy == "random":
            action = rng.uniform(-1, 1, 7)
        else:
            action = RLBENCH_ACTION_LAYOUT.to_normalized(policy(**layout.extract_numpy(obs)))
        obs, reward, terminated, truncated, info = env.step(action)
        assert reward == float(info["success"][0])
        if terminated or truncated:
            assert terminated == bool(info["success"][0])
            return bool(info["success"][0])


def test_public_api():
    assert len(RLBENCH_LIKE_TASKS) == 12 and len(set(RLBENCH_LIKE_TASKS)) == 12
    assert RLBENCH_LIKE_TASKS[0] == "push_button" and RLBENCH_LIKE_TASKS[-1] == "phone_on_base"  # the paper's order
    from torchrl_rlingua.envs import RLBENCH_LIKE_TASKS as exported, make_rlbench_like_env  # noqa: F401
    assert exported == RLBENCH_LIKE_TASKS
    assert RLBENCH_ACTION_LAYOUT.dim == 7
    phys = RLBENCH_ACTION_LAYOUT.to_physical(np.ones(7))
    np.testing.assert_allclose(phys, [0.05] * 3 + [0.15] * 3 + [1.0])
    for task in IMPLEMENTED:
        assert task in RLBENCH_OBSERVATION_LAYOUTS and task in RLBENCH_CONTROLLERS and task in RLBENCH_GYM_ENVS
    with pytest.raises(ValueError):
        make_gym_env("no_such_task")


def test_primitives():
    assert is_close([0, 0, 0], [0.003, 0, 0], 0.005) and not is_close(0.0, 0.1, 0.05)
    assert abs(normalize_euler_angle(3 * np.pi / 2) + np.pi / 2) < 1e-9
    a = get_action(np.zeros(3), np.array([np.pi - 0.05, 0, 0]), np.array([0.2, -0.01, 0]),
                   np.array([-np.pi + 0.05, 0, 1.0]), gripper_open=False)
    np.testing.assert_allclose(a, [0.05, -0.01, 0, 0.1, 0, 0.15, -1.0], atol=1e-9)
    for e in ([0.3, -0.2, 1.0], [np.pi, 0.1, -2.0]):
        q = euler_to_quaternion(e)  # x, y, z, w
        np.testing.assert_allclose(quat_wxyz_to_mat([q[3], q[0], q[1], q[2]]), euler_to_mat(e), atol=1e-9)
        np.testing.assert_allclose(euler_to_mat(mat_to_euler(euler_to_mat(e))), euler_to_mat(e), atol=1e-9)
        np.testing.assert_allclose(quat_wxyz_to_mat(euler_to_quat_wxyz(e)), euler_to_mat(e), atol=1e-9)


@pytest.mark.parametrize("task", IMPLEMENTED)
def test_build_reset_randomized_and_step(task):
    env = env_for(task)
    dim = RLBENCH_TASK_CLASSES[task].field_sizes()
    layout = RLBENCH_OBSERVATION_LAYOUTS[task]
    obs0, info = env.reset(seed=1)
    assert obs0["observation"].dtype == np.float32 and obs0["observation"].shape == (sum(dim.values()),)
    assert not info["success"][0]
    obs1, _ = env.reset(seed=2)
    objects = [n for n in layout.names if n.endswith("_position") and not n.startswith("gripper")]
    assert objects, "a task observes at least one object"
    moved = [np.linalg.norm(layout.extract_numpy(obs0)[n] - layout.extract_numpy(obs1)[n]) for n in objects]
    assert max(moved) > 0.02, f"object poses are not randomized: {dict(zip(objects, moved))}"
    obs2, _ = env.reset(seed=1)
    np.testing.assert_allclose(obs2["observation"], obs0["observation"], atol=1e-5)  # seeded resets repeat
    obs, reward, terminated, truncated, info = env.step(np.random.default_rng(0).uniform(-1, 1, 7).astype(np.float32))
    assert obs["observation"].shape == obs0["observation"].shape and np.isfinite(obs["observation"]).all()
    assert reward in (0.0, 1.0) and info["success"].dtype == bool and info["success"].shape == (1,)


@pytest.mark.parametrize("task", IMPLEMENTED)
def test_full_command_moves_full_step(task):
    env = env_for(task)
    t = env.task
    for axis in range(6):
        for sign in (1.0, -1.0):
            env.reset(seed=3)
            pos0, mat0 = t.grip_pose()
            action = np.zeros(7)
            action[6] = 1.0
            action[axis] = sign
            env.step(action)
            pos1, mat1 = t.grip_pose()
            if axis < 3:
                assert abs(pos1[axis] - pos0[axis]) >= 0.04, (axis, sign, pos1 - pos0)
                assert np.linalg.norm(np.delete(pos1 - pos0, axis)) < 0.01
            else:
                assert rotation_angle_between(mat0, mat1) >= 0.12, (axis, sign)
                assert np.linalg.norm(pos1 - pos0) < 0.01
                e0, e1 = mat_to_euler(mat0), mat_to_euler(mat1)
                assert abs(normalize_euler_angle(e1[axis - 3] - e0[axis - 3])) >= 0.12


@pytest.mark.parametrize("task", IMPLEMENTED)
def test_observation_names_match_simulator(task):
    env = env_for(task)
    t = env.task
    layout = RLBENCH_OBSERVATION_LAYOUTS[task]
    obs, _ = env.reset(seed=4)
    obs, *_ = env.step(np.array([0.3, -0.2, -0.4, 0.2, -0.1, 0.3, -1.0]))
    named = layout.extract_numpy(obs)
    d, m = t.mj_data, t.mj_model
    import mujoco

    site = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "gripper0_right_grip_site")
    np.testing.assert_allclose(named["gripper_position"], d.site_xpos[site], atol=1e-5)
    assert rotation_angle_between(euler_to_mat(named["gripper_euler"]), d.site_xmat[site].reshape(3, 3)) < 1e-4
    assert named["gripper_open"][0] == 0.0  # closed was commanded
    for prefix, kind, name in t.observed_objects:
        if kind == "body":
            i = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, name)
            pos, mat = d.xpos[i], d.xmat[i].reshape(3, 3)
        else:
            i = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, name)
            pos, mat = d.site_xpos[i], d.site_xmat[i].reshape(3, 3)
        np.testing.assert_allclose(named[f"{prefix}_position"], pos, atol=1e-5)
        assert rotation_angle_between(euler_to_mat(named[f"{prefix}_euler"]), mat) < 1e-4


def _stated_rate(task):
    return importlib.import_module(f"torchrl_rlingua.controllers.rlbench.{task}").SUCCESS_RATE


@pytest.mark.parametrize("task", IMPLEMENTED)
def test_controller_succeeds(task):
    rate = _stated_rate(task)
    assert rate is not None and 0.0 < rate <= 1.0
    env = env_for(task)
    seeds = range(100, 106)
    wins = sum(run_episode(env, task, s, RLBENCH_CONTROLLERS[task]) for s in seeds)
    assert wins / len(seeds) >= rate - 0.25, f"{task}: {wins}/{len(seeds)} vs stated {rate}"


@pytest.mark.parametrize("task", IMPLEMENTED)
def test_random_policy_fails(task):
    env = env_for(task)
    assert not any(run_episode(env, task, s, "random") for s in range(200, 203))


@pytest.mark.parametrize("task", IMPLEMENTED)
def test_torchrl_env_specs(task):
    from torchrl.envs.utils import check_env_specs

    env = make_rlbench_like_env(task, seed=0)
    check_env_specs(env)
    td = env.rollout(3, break_when_any_done=False)
    assert td["observation"].dtype.is_floating_point and td["observation"].shape[-1] == RLBENCH_OBSERVATION_LAYOUTS[task].fields[
        RLBENCH_OBSERVATION_LAYOUTS[task].names[-1]].stop
    assert td["next", "success"].dtype.is_floating_point is False and td["next", "success"].shape[-1] == 1
    for key in ("done", "terminated", "truncated", "reward"):
        assert ("next", key) in td.keys(True)
    # named fields through the layout on a TensorDict
    fields = RLBENCH_OBSERVATION_LAYOUTS[task].extract(td)
    assert fields["gripper_position"].shape == (3, 3)
    env.close()
