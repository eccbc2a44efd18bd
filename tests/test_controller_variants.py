"""The imperfect controller variants (issue 23 §1): registered, loadable by name and through the
sandbox from their files, calibrated near 0.2 and 0.5 success alone, and honest about their rates.

The measured check is cheap (20 seeded episodes of two panda tasks); the 100-episode figures in the
docstrings are measured with ``python -m torchrl_rlingua controller TASK --episodes 100 --variant NAME``.
"""
from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from torchrl_rlingua.controllers.loading import load_controller_file, load_task_controller
from torchrl_rlingua.controllers.panda import variants as panda_variants
from torchrl_rlingua.controllers.rlbench import variants as rlbench_variants
from torchrl_rlingua.tasks import get_task

PANDA_MODULES = {"PandaReach": "reach", "PandaPush": "push", "PandaPickAndPlace": "pick_and_place",
                 "PandaSlide": "slide", "PandaStack": "stack"}
PANDA_DIR = Path(panda_variants.__file__).parent
ALL_VARIANTS = {**panda_variants.VARIANTS, **rlbench_variants.VARIANTS}
CALIBRATED = {**panda_variants.CALIBRATED, **rlbench_variants.CALIBRATED}
CASES = [(t, v) for t, vs in ALL_VARIANTS.items() for v in vs]


def variant_file(task: str, variant: str) -> Path:
    if task in PANDA_MODULES:
        return PANDA_DIR / f"{PANDA_MODULES[task]}_{variant.replace('-', '_').replace('.', '_')}.py"
    return rlbench_variants.variant_path(task, variant)


def docstring_rate(task: str, variant: str) -> float:
    text = variant_file(task, variant).read_text()
    match = re.search(r"Measured: success (\d\.\d\d) over 100 seeded episodes", text)
    assert match, f"{task}/{variant}: no measured rate in the docstring"
    assert f"controller {task} --episodes 100 --variant {variant}" in text, "the measuring command is missing"
    return float(match.group(1))


def test_the_declared_tasks_register_their_variants():
    assert set(ALL_VARIANTS) == set(PANDA_MODULES) | {"push_button", "open_drawer", "put_item_in_container",
                                                      "take_usb_out_of_computer"}
    for task, variants in ALL_VARIANTS.items():
        spec = get_task(task)
        assert spec.controller_variants[0] == "polished"
        assert spec.controller_variants[1:] == variants, task
    # the drafts exist wherever the recorded dialogue's first reply differs from the polished one
    assert all("draft" in vs for t, vs in ALL_VARIANTS.items() if t != "PandaReach")


@pytest.mark.parametrize("task", sorted(CALIBRATED))
def test_each_task_has_a_variant_near_0_2_and_one_near_0_5(task):
    calibrated = CALIBRATED[task]
    assert set(calibrated) == {0.2, 0.5}
    for target, variant in calibrated.items():
        assert variant in ALL_VARIANTS[task] and variant != "draft"
        rate = docstring_rate(task, variant)
        assert abs(rate - target) <= 0.2, f"{task}/{variant}: measured {rate}, calibrated near {target}"
        text = variant_file(task, variant).read_text()
        assert f"Calibrated: the ~{target} variant of {task}" in text
        assert "Mistake:" in text and "How it fails:" in text and "@" not in text.split('"""')[1]


def _observations(task: str, episodes: int = 2) -> list:
    """Named inputs from the first steps of a couple of seeded episodes (random actions)."""
    spec = get_task(task)
    env = spec.gym_env()
    rng = np.random.default_rng(0)
    out = []
    try:
        for seed in range(episodes):
            obs, _ = env.reset(seed=seed)
            for _ in range(3):
                out.append(spec.observations.extract_numpy(obs))
                obs, *_ = env.step(rng.uniform(-1, 1, spec.actions.dim).astype(np.float32))
    finally:
        env.close()
    return out


@pytest.mark.parametrize("task", sorted(ALL_VARIANTS))
def test_every_variant_loads_by_name_and_from_its_file_through_the_sandbox(task):
    observations = _observations(task)
    for variant in ALL_VARIANTS[task]:
        by_name = load_task_controller(task, variant=variant)
        docstring_rate(task, variant)
        sandboxed = load_controller_file(variant_file(task, variant), task=task)
        try:
            for inputs in observations:
                args = {n: inputs[n].copy() for n in sandboxed.input_names}
                expected = np.asarray(by_name(**{k: v.copy() for k, v in args.items()}), dtype=np.float64)
                assert expected.shape == (get_task(task).actions.dim,), (task, variant)
                np.testing.assert_allclose(np.asarray(sandboxed(**args), dtype=np.float64), expected,
                                           err_msg=f"{task}/{variant}")
        finally:
            sandboxed.close()
    with pytest.raises(ValueError, match="no controller variant"):
        load_task_controller(task, variant="no-such-variant")


@pytest.mark.parametrize("task, variant", [("PandaReach", "xy-swapped"), ("PandaPickAndPlace", "high-grasp")])
def test_a_calibrated_variant_is_clearly_worse_than_polished_and_near_its_figure(task, variant):
    from torchrl_rlingua.controllers.evaluate import evaluate_controller

    episodes = 20
    polished = evaluate_controller(task, load_task_controller(task), episodes=episodes).success_rate
    worse = evaluate_controller(task, load_task_controller(task, variant=variant), episodes=episodes).success_rate
    assert worse <= polished - 0.3, (polished, worse)
    assert abs(worse - docstring_rate(task, variant)) <= 0.25, worse  # 20 episodes: a wide band


def test_arctan_heading_pushes_away_from_a_target_behind_the_cube_only():
    polished = load_task_controller("PandaPush")
    arctan = load_task_controller("PandaPush", variant="arctan-heading")
    gripper = np.array([0.0, -0.15, 0.10])
    cube = np.array([0.0, 0.0, 0.02])
    ahead, behind = np.array([0.10, 0.03, 0.02]), np.array([-0.10, 0.03, 0.02])
    def dx(c, target):
        return c(gripper_position=gripper, object_position=cube, target_position=target)[0]

    assert dx(polished, ahead) < 0 and dx(arctan, ahead) < 0    # both go round to the cube's -x side
    assert dx(polished, behind) > 0                             # the +x side, to push it towards -x
    assert dx(arctan, behind) < 0                               # the -x side: it will push the cube away


def test_cli_controller_help_names_its_own_arguments(capsys):
    from torchrl_rlingua.cli import main

    with pytest.raises(SystemExit) as stop:
        main(["controller", "--help"])
    assert stop.value.code == 0
    out = capsys.readouterr().out
    assert out.startswith("usage: rlingua controller") and "--variant" in out
