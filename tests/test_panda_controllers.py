"""The shipped panda-gym rule-based controllers and :func:`evaluate_controller`.

Each controller's success over its first few seeded episodes is checked against the 100-episode
rate measured in its module docstring (seeds 0..99). Tolerance: the first ``n`` episodes of an
evaluation are exactly the first ``n`` episodes of the 100-episode run (same seeds, same order,
same env), so on the machine that measured the rates these checks are deterministic. On another
platform pybullet's floating point can differ and contact-rich episodes then come out as fresh
draws; the tolerance ``max(0.1, 3 * sqrt(p * (1 - p) / n))`` covers three binomial standard
errors of an ``n``-episode estimate of a rate ``p`` (and at least one failure in ten for a rate
measured as 1.0), while still failing for a controller that has really broken.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from torchrl_rlingua.controllers.panda import PANDA_CONTROLLERS
from torchrl_rlingua.controllers.evaluate import ControllerReport, evaluate_controller
from torchrl_rlingua.envs.panda_layouts import PANDA_OBSERVATION_LAYOUTS, PANDA_TASKS

#: 100-episode success rates (seeds 0..99) from each controller module's docstring.
MEASURED_RATE = {
    "PandaReach": 1.00,
    "PandaPush": 1.00,
    "PandaPickAndPlace": 1.00,
    "PandaSlide": 0.92,
    "PandaStack": 0.97,
}
EPISODES = {"PandaReach": 10, "PandaPush": 20, "PandaPickAndPlace": 20, "PandaSlide": 20, "PandaStack": 20}


def tolerance(rate: float, episodes: int) -> float:
    return max(0.1, 3.0 * math.sqrt(rate * (1.0 - rate) / episodes))


@pytest.mark.parametrize("task", PANDA_TASKS)
def test_shipped_controller_meets_its_measured_rate(task):
    n = EPISODES[task]
    report = evaluate_controller(task, PANDA_CONTROLLERS[task], episodes=n, seed=0)
    assert report.controller_errors == 0, report.first_error
    assert len(report.successes) == n
    assert report.success_rate >= MEASURED_RATE[task] - tolerance(MEASURED_RATE[task], n), report.summary()


def test_module_docstrings_state_the_measured_rate():
    import importlib

    for task, module in [("PandaReach", "reach"), ("PandaPush", "push"), ("PandaPickAndPlace", "pick_and_place"),
                         ("PandaSlide", "slide"), ("PandaStack", "stack")]:
        doc = importlib.import_module(f"torchrl_rlingua.controllers.panda.{module}").__doc__
        assert f"success {MEASURED_RATE[task]:.2f}" in doc, module
        assert f"python -m torchrl_rlingua.controllers.evaluate {task} --episodes 100" in doc, module


def test_random_actions_do_much_worse_on_push():
    rng = np.random.default_rng(0)

    def random_controller():
        return rng.uniform(-0.05, 0.05, size=3)

    n = 20
    shipped = evaluate_controller("PandaPush", PANDA_CONTROLLERS["PandaPush"], episodes=n)
    random = evaluate_controller("PandaPush", random_controller, episodes=n)
    assert random.controller_errors == 0
    assert random.success_rate <= shipped.success_rate - 0.5, (random.summary(), shipped.summary())
    assert random.diagnostics["final_dist/object-target"] > 0.05


def test_action_noise_is_seeded_per_episode_and_costs_precision_tasks_their_success():
    reach = PANDA_CONTROLLERS["PandaReach"]
    clean = evaluate_controller("PandaReach", reach, episodes=5)
    noisy = [evaluate_controller("PandaReach", reach, episodes=5, action_noise=0.5) for _ in range(2)]
    assert noisy[0].episode_lengths == noisy[1].episode_lengths and noisy[0].successes == noisy[1].successes
    assert noisy[0].episode_lengths != clean.episode_lengths  # the noise moved the hand
    push = evaluate_controller("PandaPush", PANDA_CONTROLLERS["PandaPush"], episodes=10)
    shaken = evaluate_controller("PandaPush", PANDA_CONTROLLERS["PandaPush"], episodes=10, action_noise=1.0)
    assert shaken.success_rate <= push.success_rate - 0.3, (shaken.summary(), push.summary())


def test_raising_controller_is_recorded_not_raised():
    def broken(gripper_position, target_position):
        raise ZeroDivisionError("boom")

    report = evaluate_controller("PandaReach", broken, episodes=3)
    assert isinstance(report, ControllerReport)
    assert report.success_rate == 0.0
    assert report.controller_errors == 3 and report.error_episodes == [0, 1, 2]
    assert "ZeroDivisionError: boom" in report.first_error
    assert report.episode_lengths == [0, 0, 0]
    assert "controller errors in 3 episode(s)" in report.summary()


def test_cli_reports_a_controller_files_error_in_one_line_quoting_its_code(tmp_path, capsys):
    from torchrl_rlingua.controllers.evaluate import main

    path = tmp_path / "index_bug.py"
    path.write_text("import numpy as np\ndef controller(gripper_position, target_position):\n"
                    "    return target_position[5]\n")
    main(["PandaReach", "--controller", str(path), "--episodes", "2"])
    out = capsys.readouterr().out
    assert "Traceback" not in out
    line = next(ln for ln in out.splitlines() if ln.startswith("controller errors in 2 episode(s)"))
    assert "IndexError" in line and "(at line 3: return target_position[5])" in line, out
    main(["PandaReach", "--controller", str(path), "--episodes", "1", "--traceback"])
    assert "Traceback (most recent call last)" in capsys.readouterr().out


def test_nan_and_wrong_shape_actions_are_failures():
    nan = evaluate_controller("PandaPush", lambda gripper_position: np.full(3, np.nan), episodes=2)
    assert nan.success_rate == 0.0 and nan.controller_errors == 2
    assert "non-finite" in nan.first_error

    # PickAndPlace needs a 4-D action; a 3-D one is a controller bug, not a crash
    short = evaluate_controller("PandaPickAndPlace", lambda gripper_position: np.zeros(3), episodes=2)
    assert short.success_rate == 0.0 and short.controller_errors == 2
    assert "shape (3,)" in short.first_error

    # an error part-way through an episode keeps the steps already taken
    calls = {"n": 0}

    def late_nan(gripper_position, target_position):
        calls["n"] += 1
        return np.array([np.nan, 0.0, 0.0]) if calls["n"] > 1 else np.zeros(3)

    late = evaluate_controller("PandaReach", late_nan, episodes=1, seed=1)
    assert late.controller_errors == 1 and late.episode_lengths == [1]
    assert "final_dist/gripper-target" in late.diagnostics


def test_controller_inputs_follow_its_signature():
    seen = {}

    def wants_all(**inputs):
        seen.update({k: v.shape for k, v in inputs.items()})
        return np.zeros(3)

    evaluate_controller("PandaPush", wants_all, episodes=1, max_steps=2)
    assert set(seen) == set(PANDA_OBSERVATION_LAYOUTS["PandaPush"].names)
    assert seen["object_position"] == (3,)

    def unknown(gripper_position, banana):
        return np.zeros(3)

    report = evaluate_controller("reach", unknown, episodes=2)
    assert report.task == "PandaReach"
    assert report.controller_errors == 2 and "banana" in report.first_error


@pytest.mark.parametrize("task", ["PandaPush", "PandaPickAndPlace", "PandaStack"])
def test_layout_matches_the_simulator(task):
    import gymnasium as gym
    import panda_gym  # noqa: F401

    env = gym.make(f"{task}-v3")
    sim = env.unwrapped.sim
    robot = env.unwrapped.robot
    layout = PANDA_OBSERVATION_LAYOUTS[task]
    objects = ["object"] if "object_position" in layout.names else ["object1", "object2"]
    try:
        obs, _ = env.reset(seed=3)
        rng = np.random.default_rng(0)
        for step in range(6):
            inputs = layout.extract_numpy(obs)
            np.testing.assert_allclose(inputs["gripper_position"], robot.get_ee_position(), atol=1e-6)
            np.testing.assert_allclose(inputs["gripper_velocity"], robot.get_ee_velocity(), atol=1e-5)
            for name in objects:
                np.testing.assert_allclose(inputs[f"{name}_position"], sim.get_base_position(name), atol=1e-6)
            if "gripper_finger_distance" in inputs:
                np.testing.assert_allclose(inputs["gripper_finger_distance"][0], robot.get_fingers_width(), atol=1e-6)
            obs, *_ = env.step(rng.uniform(-1, 1, env.action_space.shape).astype(np.float32))
    finally:
        env.close()
