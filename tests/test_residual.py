"""Residual RL on the controller (``--residual-scale``): the env executes the controller's action plus
the policy's bounded correction, so a zero correction is the controller itself."""
import json

import pytest
import torch
from tensordict.nn import TensorDictModule
from torchrl.data import LazyTensorStorage, TensorDictReplayBuffer
from torchrl.objectives import SoftUpdate

from conftest import make_loss, transitions
from torchrl_rlingua.controllers import ControllerModule, load_task_controller
from torchrl_rlingua.controllers.residual import BASE_ACTION_KEY, ControllerResidual
from torchrl_rlingua.envs import make_panda_env, make_task_env
from torchrl_rlingua.evaluation import evaluate_policy
from torchrl_rlingua.train import ConfigError, resolve, train
from torchrl_rlingua.train.builders import make_env, make_networks
from torchrl_rlingua.train.deviation import policy_against_controller
from torchrl_rlingua.train.heldout import heldout_controller, heldout_rounds, heldout_success
from torchrl_rlingua.train.learner import TD3Learner
from torchrl_rlingua.train.run_dir import load_run

TASK = "PandaPush"


def residual_env(scale: float, seed: int = 3):
    env = make_task_env(TASK, seed=seed)
    env.append_transform(ControllerResidual(
        ControllerModule(load_task_controller(TASK), env.observation_layout, env.action_layout), scale))
    return env


def constant(value: float):
    """A policy whose correction is ``value`` in every dimension."""
    return TensorDictModule(lambda base: torch.full_like(base, value), in_keys=[BASE_ACTION_KEY], out_keys=["action"])


def test_a_zero_correction_plays_the_controller_step_for_step():
    plain = make_task_env(TASK, seed=3)
    controller = ControllerModule(load_task_controller(TASK), plain.observation_layout, plain.action_layout)
    alone = plain.rollout(50, controller, break_when_any_done=True)
    residual = residual_env(0.3).rollout(50, constant(0.0), break_when_any_done=True)
    assert residual.shape == alone.shape
    torch.testing.assert_close(residual["next", "observation"], alone["next", "observation"], rtol=0, atol=0)
    # What the env wrote as the base is what the controller chose at the same state.
    torch.testing.assert_close(residual[BASE_ACTION_KEY], alone["action"], rtol=0, atol=1e-6)
    # The stored action is the correction, not the executed one.
    assert residual["action"].abs().max() == 0


def test_the_executed_action_is_the_base_plus_the_scaled_correction_clamped():
    env = residual_env(0.25)
    td = env.reset()
    base = td[BASE_ACTION_KEY]
    td["action"] = torch.full_like(base, 1.0)
    executed = env.transform[-1].inv(td.clone())["action"]
    torch.testing.assert_close(executed, (base + 0.25).clamp(-1, 1))
    td["action"] = torch.full_like(base, -1.0)
    torch.testing.assert_close(env.transform[-1].inv(td.clone())["action"], (base - 0.25).clamp(-1, 1))
    assert BASE_ACTION_KEY in env.observation_spec.keys()


def test_a_correction_changes_the_episode():
    still = residual_env(0.3).rollout(20, constant(0.0))
    pushed = residual_env(0.3).rollout(20, constant(0.5))
    assert not torch.equal(still["next", "observation"], pushed["next", "observation"])


def test_the_scale_must_be_positive():
    env = make_task_env(TASK, seed=0)
    controller = ControllerModule(load_task_controller(TASK), env.observation_layout, env.action_layout)
    with pytest.raises(ValueError, match="scale"):
        ControllerResidual(controller, 0.0)


@pytest.mark.parametrize("flags, message", [
    ({"method": "rlingua", "her_ratio": 0.0}, "needs --method td3"),
    ({"method": "td3"}, "needs --her-ratio 0"),
    ({"method": "td3", "her_ratio": 0.0, "residual_scale": -0.1}, "--residual-scale must be >= 0"),
])
def test_residual_settings_that_cannot_work_are_one_line_errors(flags, message):
    with pytest.raises(ConfigError, match=message):
        resolve({"task": TASK, "residual_scale": 0.3, **flags})


def test_the_residual_policy_starts_as_the_controller_and_reads_its_action():
    cfg = resolve({"task": TASK, "method": "td3", "her_ratio": 0.0, "residual_scale": 0.3}).config
    env = make_env(cfg, seed=0)
    nets = make_networks(cfg, env)
    assert BASE_ACTION_KEY in nets.actor.in_keys
    td = env.reset()
    assert nets.actor(td)["action"].abs().max() == 0
    # The controller alone is measured on the plain task, where its action is the action.
    assert BASE_ACTION_KEY not in make_env(cfg, seed=0, residual=False).observation_spec.keys()


def test_without_actor_updates_only_the_critics_and_targets_learn():
    loss = make_loss(make_panda_env("PandaReach"))
    optim_actor, optim_critic = (torch.optim.Adam(p.values(True, True), lr=1e-2)
                                 for p in (loss.actor_network_params, loss.qvalue_network_params))
    learner = TD3Learner(loss, optim_actor, optim_critic, SoftUpdate(loss, tau=0.5), batch_size=16, policy_delay=1)
    actor_before = loss.actor_network_params.clone()
    critic_before = loss.qvalue_network_params.clone()
    target_critic_before = loss.target_qvalue_network_params.clone()
    buffer, empty = (TensorDictReplayBuffer(storage=LazyTensorStorage(64)) for _ in range(2))
    buffer.extend(transitions(64))
    metrics = learner.update(buffer, empty, 4, train_actor=False)
    assert "loss_actor_total" not in metrics
    assert (loss.actor_network_params == actor_before).all()
    assert not (loss.qvalue_network_params == critic_before).all()
    assert not (loss.target_qvalue_network_params == target_critic_before).all()
    learner.update(buffer, empty, 2)
    assert not (loss.actor_network_params == actor_before).all()


def test_a_residual_run_trains_measures_its_controller_and_evaluates_held_out(tmp_path):
    out = tmp_path / "run"
    summary = train(resolve({"task": TASK, "method": "td3", "her_ratio": 0.0, "residual_scale": 0.3,
                             "total_steps": 300, "eval_interval": 300, "eval_episodes": 3, "learning_starts": 50,
                             "actor_learning_starts": 200, "batch_size": 32, "out": str(out), "progress": False}))
    assert summary["finished"] and summary["controller_success"] is not None
    assert summary["routed_llm"] == 0  # nothing is mixed: the controller acts inside the env
    evals = json.loads((out / "progress.json").read_text())["evals"]
    assert evals[0]["p"] == 0.0
    run = load_run(out)
    controller = heldout_controller(run, 4)
    # The policy's correction started at 0, so at step 0 it was the controller: at the end it is
    # evaluated on the residual env and the controller on the plain one, both on the same episodes.
    assert set(heldout_success(run, 4)) >= {"live", "target"}
    plain = make_task_env(TASK)
    alone = ControllerModule(load_task_controller(TASK), plain.observation_layout, plain.action_layout)
    expected = [evaluate_policy(plain, alone, n, seed=s).success_rate * n for n, s in heldout_rounds(run, 4)]
    assert controller["success"] == pytest.approx(sum(expected) / 4)
    # Where the executed action departs from the controller's: never by more than the scale.
    for deviation in policy_against_controller(run, 2, ["live"]):
        assert deviation.episodes == 2
        assert max(deviation.gap_all) <= 0.3 + 1e-6


def test_the_residual_penalty_is_the_mean_squared_correction_added_to_the_actor_loss():
    env = make_panda_env("PandaReach")
    batch = transitions(32)
    with_penalty, without = make_loss(env, lambda_residual=0.4), make_loss(env)
    loss_with, meta = with_penalty.actor_loss(batch)
    loss_without, _ = without.actor_loss(batch)
    with without.actor_network_params.to_module(without.actor_network):
        actions = without.actor_network(batch.select(*without.actor_network.in_keys).clone())["action"]
    expected = 0.4 * actions.pow(2).sum(-1).mean()
    torch.testing.assert_close(loss_with - loss_without, expected)
    torch.testing.assert_close(meta["loss_imitation"], expected)
    # The standalone forward reports it in loss_imitation too.
    torch.testing.assert_close(with_penalty(batch.clone())["loss_imitation"], expected)
    with pytest.raises(ConfigError, match="needs --residual-scale"):
        resolve({"task": TASK, "residual_penalty": 0.4})
