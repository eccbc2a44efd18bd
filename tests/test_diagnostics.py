"""The diagnostics in benchmarks/ (bc_probe, label_error, target_actor_eval, action_swap) on small real runs."""
import ast
from pathlib import Path

import torch
from conftest import load_repo_script

ROOT = Path(__file__).resolve().parents[1]


def test_the_benchmark_scripts_import_the_package_not_each_other():
    scripts = {p.stem for p in (ROOT / "benchmarks").glob("*.py")}
    for path in sorted((ROOT / "benchmarks").rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            names = ([a.name for a in node.names] if isinstance(node, ast.Import)
                     else [node.module or ""] if isinstance(node, ast.ImportFrom) else [])
            assert not any(n.split(".")[0] in scripts for n in names), f"{path.name} imports a sibling script: {names}"


def test_finger_report_splits_saturated_and_gentle_labels():
    from torchrl_rlingua.results.diagnostics import finger_report

    label = torch.tensor([[0.0, 1.0], [0.0, -1.0], [0.0, -0.2], [0.0, -0.1]])
    pred = torch.tensor([[0.0, 0.9], [0.0, -0.8], [0.0, 0.1], [0.0, -0.1]])  # one gentle sign flipped
    saturated, gentle = finger_report(pred, label)
    assert "0.50 of steps" in saturated and "sign agreement 1.00" in saturated
    assert "0.50 of steps" in gentle and "sign agreement 0.50" in gentle and "error 0.045" in gentle


def test_relabelling_with_the_shipped_controller_reproduces_the_collected_labels(tmp_path):
    from torchrl_rlingua.envs import make_task_env
    from torchrl_rlingua.models import observation_keys

    load_repo_script("examples/train_rlingua.py").main(
        ["--total-steps", "150", "--eval-interval", "150", "--eval-episodes", "1", "--learning-starts", "50",
         "--batch-size", "16", "--out", str(tmp_path), "--no-progress", "--lambda-label", "1"])
    probe = load_repo_script("benchmarks/bc_probe.py")
    env = make_task_env("PandaReach")
    obs, target = probe.cloning_data(tmp_path, observation_keys(env), with_labels=True)
    assert len(obs) > 50
    relabelled = probe.controller_actions(env, "PandaReach", str(ROOT / "torchrl_rlingua/controllers/panda/reach.py"), obs)
    torch.testing.assert_close(relabelled, target)
    # another controller gives other targets on the same states
    halved = tmp_path / "halved.py"
    halved.write_text("def controller(gripper_position, target_position):\n"
                      "    return 0.5 * (target_position - gripper_position)\n")
    assert not torch.allclose(probe.controller_actions(env, "PandaReach", str(halved), obs), target)


def test_a_runs_three_weight_sets_load_and_target_actor_eval_plays_them(tmp_path):
    from torchrl_rlingua.train import load_run

    load_repo_script("examples/train_rlingua.py").main(
        ["--total-steps", "200", "--eval-interval", "200", "--eval-episodes", "1", "--learning-starts", "50",
         "--batch-size", "16", "--out", str(tmp_path), "--no-progress", "--eval-average", "0.001",
         "--hidden", "32", "32"])
    script = load_repo_script("benchmarks/target_actor_eval.py")
    _, weights = load_run(tmp_path).load_actor()
    assert set(weights) == {"live", "target", "average"}
    live, target, average = (weights[k]["module", "mlp", "0", "weight"] for k in ("live", "target", "average"))
    # ~75 actor updates: the target (tau 0.005) moved further from the start than the slower average
    assert not torch.allclose(live, target) and not torch.allclose(target, average)
    assert (average - live).abs().sum() > (target - live).abs().sum()
    rates = script.compare(tmp_path, rounds=1, episodes=2)
    assert set(rates) == {"live", "target", "average"} and all(0 <= r <= 1 for r in rates.values())


def test_open_label_share_of_neighbours_reads_the_labels_next_to_each_row():
    label_error = load_repo_script("benchmarks/label_error.py")
    inputs = torch.cat([torch.zeros(20, 2), torch.ones(20, 2) * 10]) + 0.01 * torch.randn(40, 2)
    finger = torch.cat([torch.ones(20), -0.1 * torch.ones(20)])  # cluster 0 opens, cluster 1 squeezes
    first, second = torch.arange(40) < 20, torch.arange(40) >= 20
    assert label_error.open_label_share_of_neighbours(inputs, finger, first, k=5) == 1.0
    assert label_error.open_label_share_of_neighbours(inputs, finger, second, k=5) == 0.0


def test_proportional_stack_variant_commands_width_errors(tmp_path):
    import numpy as np
    from torchrl_rlingua.controllers import load_task_controller

    path = tmp_path / "stack_proportional.py"
    variant = load_repo_script("benchmarks/variants/stack_proportional_fingers.py")
    path.write_text(variant.proportional_variant(variant.SHIPPED.read_text()))
    state = dict(gripper_position=np.array([0.0, 0.0, 0.2]), gripper_finger_distance=np.array([0.05]),
                 object1_position=np.array([0.1, 0.1, 0.02]), object2_position=np.array([-0.1, -0.1, 0.02]),
                 target1_position=np.array([0.0, 0.1, 0.02]), target2_position=np.array([0.0, 0.1, 0.06]))
    shipped, proportional = load_task_controller("PandaStack"), load_task_controller("PandaStack", str(path))
    assert shipped(**state)[-1] == 0.2  # approaching object1: open at full force
    assert np.isclose(proportional(**state)[-1], 0.08 - 0.05)  # approaching: open to the fingers' limit
    np.testing.assert_allclose(proportional(**state)[:3], shipped(**state)[:3])  # the arm moves the same


def test_action_swap_takes_the_chosen_dimensions_from_the_controller(tmp_path):
    import pytest
    from tensordict import TensorDict
    from tensordict.nn import TensorDictModule
    from torchrl_rlingua.controllers import ControllerModule

    script = load_repo_script("benchmarks/action_swap.py")
    actor = TensorDictModule(lambda obs: torch.zeros(*obs.shape[:-1], 4), in_keys=["observation"], out_keys=["action"])
    commands = TensorDictModule(lambda obs: torch.arange(1.0, 5.0).expand(*obs.shape[:-1], 4),
                                in_keys=["observation"], out_keys=["controller_action"])
    controller = ControllerModule(commands, out_key="controller_action")
    td = TensorDict(observation=torch.zeros(3))
    assert script.ActionSwap(actor, controller, [])(td.clone())["action"].tolist() == [0, 0, 0, 0]
    assert script.ActionSwap(actor, controller, [1, 3])(td.clone())["action"].tolist() == [0, 2, 0, 4]
    assert script.parse_groups(["xy=0,1", "fingers=3"], 4) == {"xy": [0, 1], "fingers": [3]}
    for bad in (["xy"], ["xy=0,9"], ["=1"], ["xy=a"]):
        with pytest.raises(SystemExit, match="--groups"):
            script.parse_groups(bad, 4)


def test_action_swap_on_a_run_gives_the_controller_its_own_success(tmp_path):
    load_repo_script("examples/train_rlingua.py").main(
        ["--total-steps", "100", "--eval-interval", "100", "--eval-episodes", "1", "--learning-starts", "50",
         "--batch-size", "16", "--out", str(tmp_path), "--no-progress", "--hidden", "32", "32"])
    rates = load_repo_script("benchmarks/action_swap.py").swap_success(tmp_path, None, rounds=1, episodes=10)
    assert list(rates) == ["policy", "controller xyz", "controller"]
    # Reach's action is xyz only: handing xyz over is the controller alone, which solves Reach
    assert rates["controller xyz"] == rates["controller"] >= 0.9
    assert rates["policy"] < 0.5  # 100 steps of training


def test_demos_are_the_controllers_own_actions_on_its_own_states():
    from torchrl_rlingua.envs import make_task_env
    from torchrl_rlingua.models import observation_keys

    probe = load_repo_script("benchmarks/bc_probe.py")
    env = make_task_env("PandaReach")
    obs, actions = probe.controller_demos(env, "PandaReach", 4, observation_keys(env))
    assert len(obs) == len(actions) >= 4 and actions.shape[-1] == 3
    relabelled = probe.controller_actions(env, "PandaReach", str(ROOT / "torchrl_rlingua/controllers/panda/reach.py"), obs)
    torch.testing.assert_close(relabelled, actions)
    again, _ = probe.controller_demos(env, "PandaReach", 4, observation_keys(env))
    torch.testing.assert_close(again["observation"], obs["observation"])  # seeded: the same episodes


def test_dagger_rounds_add_the_clones_own_states(capsys):
    probe = load_repo_script("benchmarks/bc_probe.py")
    probe.main(["--task", "PandaReach", "--demos", "3", "--updates", "4", "--eval-every", "4", "--eval-episodes", "1",
                "--dagger-rounds", "2", "--dagger-episodes", "2", "--hidden", "16"])
    out = capsys.readouterr().out
    sizes = [int(line.split(", ")[-1].split()[0]) for line in out.splitlines() if line.startswith("DAgger round")]
    assert len(sizes) == 2 and sizes[0] < sizes[1]  # each round adds the clone's episodes
    # evals at 0, 4, 8, 12 updates: one per stretch of training, none repeated at a round's start
    assert [line.split()[1] for line in out.splitlines() if line.startswith("updates")] == ["0", "4", "8", "12"]
