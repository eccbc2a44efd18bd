"""The evidence-driven schedules (--schedule trust, --q-filter-below) and outcome-filtered imitation (--imitate-successes, --label-failures)."""
import json

import pytest
import torch
from tensordict import TensorDict

from torchrl_rlingua.collectors import DecayingBernoulliSelector
from torchrl_rlingua.collectors.router import TransitionRouter
from torchrl_rlingua.train.trust import ControllerTrust


class _Loss:
    lambda_im, lambda_label = 2.0, 5.0


def test_trust_lets_go_only_once_the_policy_passes_the_controller():
    selector, loss = DecayingBernoulliSelector(0.25, 1.0), _Loss()
    trust = ControllerTrust(selector, loss, margin=0.1, window=3)
    trust.set_controller_success(0.4)
    assert trust.observe(0.1) == 1.0 and selector.p == pytest.approx(0.25) and loss.lambda_im == 2.0
    trust.observe(0.45)
    assert trust.observe(0.5) == 1.0  # mean 0.35, below the controller's 0.4: full trust
    w = trust.observe(0.6)  # mean of the last three: (0.45 + 0.5 + 0.6) / 3 = 0.5167 > 0.4 + 0.1
    assert w == 0.0 and selector.p == 0.0 and (loss.lambda_im, loss.lambda_label) == (0.0, 0.0)
    trust.observe(0.3)
    trust.observe(0.3)  # mean 0.4: back at the controller's level, full trust again
    assert trust.observe(0.45) == pytest.approx(min(1.0, (0.4 + 0.1 - (0.3 + 0.3 + 0.45) / 3) / 0.1))
    halfway = ControllerTrust(DecayingBernoulliSelector(0.5, 1.0), _Loss(), margin=0.2, window=1)
    halfway.set_controller_success(0.4)
    assert halfway.observe(0.5) == pytest.approx(0.5) and halfway.selector.p == pytest.approx(0.25)


def test_a_polished_controller_keeps_full_trust():
    selector, loss = DecayingBernoulliSelector(0.25, 1.0, p_min=0.05), _Loss()
    trust = ControllerTrust(selector, loss)
    trust.set_controller_success(1.0)
    assert all(trust.observe(s) == 1.0 for s in (0.2, 0.9, 1.0, 1.0, 1.0))
    state = trust.state_dict()
    again = ControllerTrust(DecayingBernoulliSelector(0.25, 1.0), _Loss())
    again.load_state_dict(state)
    assert again.trust == 1.0 and again.recent == [1.0, 1.0, 1.0]


def test_a_damped_trust_moves_by_at_most_its_step_and_stays_above_its_floor():
    selector, loss = DecayingBernoulliSelector(0.25, 1.0), _Loss()
    trust = ControllerTrust(selector, loss, margin=0.1, window=1, step=0.25, floor=0.2)
    trust.set_controller_success(0.3)
    seen = [trust.observe(s) for s in (0.9, 0.9, 0.9, 0.9, 0.9, 0.0, 0.0)]
    # target 0 for five evals (0.9 is past 0.3 + 0.1): down by 0.25 a time to the floor; then target 1, up by 0.25
    assert seen == pytest.approx([0.75, 0.5, 0.25, 0.2, 0.2, 0.45, 0.7])
    assert selector.p == pytest.approx(0.25 * 0.7) and loss.lambda_im == pytest.approx(2.0 * 0.7)
    undamped = ControllerTrust(DecayingBernoulliSelector(0.25, 1.0), _Loss(), margin=0.1, window=1)
    undamped.set_controller_success(0.3)
    assert [undamped.observe(s) for s in (0.9, 0.0)] == [0.0, 1.0]  # the defaults jump straight to the target
    with pytest.raises(ValueError, match="step"):
        ControllerTrust(selector, loss, step=0.0)


def _episode(tid, n, success_at):
    success = torch.zeros(n, 1, dtype=torch.bool)
    if success_at is not None:
        success[success_at] = True
    done = torch.zeros(n, 1, dtype=torch.bool)
    done[-1] = True
    return TensorDict({"observation": torch.randn(n, 2), "from_controller": torch.ones(n, 1, dtype=torch.bool),
                       ("collector", "traj_ids"): torch.full((n,), tid),
                       "next": {"success": success, "done": done}}, batch_size=[n])


@pytest.mark.parametrize("outcome_at, expected", [("ever", [True, False, True]), ("final", [False, False, True])])
def test_the_router_tags_each_step_with_its_episodes_outcome(outcome_at, expected):
    from torchrl.data import LazyTensorStorage, TensorDictReplayBuffer

    llm, rl = (TensorDictReplayBuffer(storage=LazyTensorStorage(100)) for _ in range(2))
    router = TransitionRouter(llm, rl, outcome_key=("next", "success"), outcome_at=outcome_at)
    batch = torch.cat([_episode(0, 4, 1), _episode(1, 3, None), _episode(2, 5, 4)], 0)
    router.route(batch[:6])  # episode 1 is cut by the batch boundary: held until it ends
    assert len(llm) == 4
    router.route(batch[6:])
    tags = llm[:]
    assert len(tags) == 12
    per_episode = [bool(tags["episode_success"][tags[("collector", "traj_ids")] == t].all()) for t in range(3)]
    assert per_episode == expected
    assert all(tags["episode_success"][tags[("collector", "traj_ids")] == t].unique().numel() == 1 for t in range(3))


def test_imitating_successes_leaves_failed_episodes_out_of_the_imitation_term():
    from conftest import make_small_policy

    from torchrl_rlingua.envs import make_panda_env
    from torchrl_rlingua.objectives import TD3BCLoss

    env = make_panda_env("PandaReach", seed=0)
    actor, critic, _ = make_small_policy(env)
    n = 32
    td = env.fake_tensordict().expand(n).clone()
    ctrl = td.clone()
    ctrl["action"] = torch.rand(n, 3) * 2 - 1
    solved = torch.zeros(n, 1, dtype=torch.bool)
    solved[:8] = True
    ctrl["episode_success"] = solved
    ctrl["observation"] = torch.randn(n, 6)
    td["controller"] = ctrl
    filtered = TD3BCLoss(actor, critic, action_spec=env.action_spec, imitate_successes=True, deactivate_vmap=True)
    plain = TD3BCLoss(actor, critic, action_spec=env.action_spec, deactivate_vmap=True)
    with torch.no_grad():
        pred = actor(ctrl.select("observation", "desired_goal").clone())["action"]
    per_row = (pred - ctrl["action"]).pow(2).sum(-1)
    torch.testing.assert_close(filtered.imitation_loss(td), per_row[:8].mean())
    torch.testing.assert_close(plain.imitation_loss(td), per_row.mean())
    _, meta = filtered.actor_loss(td)  # the fused path agrees
    torch.testing.assert_close(meta["loss_imitation"], per_row[:8].mean())


def test_labels_on_failures_leave_the_policys_solved_episodes_to_the_critic():
    from conftest import make_loss, transitions

    from torchrl_rlingua.envs import make_panda_env

    env = make_panda_env("PandaReach", seed=0)
    rl = transitions(64, labels=True, solved=True)
    only_failures = make_loss(env, lambda_label=1.0, label_failures=True)
    every_label = make_loss(env, lambda_label=1.0)
    with torch.no_grad():
        pred = only_failures.actor_network(rl.select("observation", "desired_goal").clone())["action"]
    per_row = (pred - rl["controller_action"]).pow(2).sum(-1)
    ok = rl["controller_ok"].squeeze(-1)
    failed = ~rl["episode_success"].squeeze(-1)
    assert 0 < int((ok & failed).sum()) < int(ok.sum())
    torch.testing.assert_close(only_failures.label_loss(rl), per_row[ok & failed].mean())
    torch.testing.assert_close(every_label.label_loss(rl), per_row[ok].mean())
    rl["episode_success"] = torch.ones(64, 1, dtype=torch.bool)  # every episode solved: no label left
    assert float(only_failures.label_loss(rl).detach()) == 0.0
    del rl["episode_success"]
    with pytest.raises(KeyError, match="label_failures needs"):
        only_failures.label_loss(rl)


def test_rlingua_train_with_labels_on_failures_records_each_steps_episode_outcome(tmp_path):
    from torchrl.checkpoint import Checkpoint

    from torchrl_rlingua.train import builders as B
    from torchrl_rlingua.train import resolve, train
    from torchrl_rlingua.train.run_dir import load_run

    train(resolve({"total_steps": 300, "eval_interval": 300, "eval_episodes": 3, "learning_starts": 50,
                   "batch_size": 16, "hidden": [32, 32], "out": str(tmp_path), "progress": False,
                   "lambda_label": 1.0, "label_failures": True}))
    run = load_run(tmp_path)
    assert run.config.label_failures
    env = B.make_env(run.config, seed=0)
    buffers = B.make_replay_buffers(run.config, env, capacity=run.replay_capacity)
    Checkpoint(rl_buffer=buffers.rl_buffer).load(tmp_path / "checkpoint", components=["rl_buffer"])
    rows = buffers.rl_buffer[:]
    solved, traj = rows["episode_success"].squeeze(-1), rows[("collector", "traj_ids")]
    assert len(rows) > 0 and all(solved[traj == t].unique().numel() == 1 for t in traj.unique())


def test_rlingua_train_with_the_trust_schedule_and_success_filtering(tmp_path):
    from torchrl_rlingua.cli import main

    assert main(["train", "--total-steps", "300", "--eval-interval", "100", "--eval-episodes", "3",
                 "--learning-starts", "50", "--batch-size", "16", "--hidden", "32", "32", "--out", str(tmp_path),
                 "--no-progress", "--schedule", "trust", "--imitate-successes"]) == 0
    progress = json.loads((tmp_path / "progress.json").read_text())
    assert 0.0 <= progress["controller_success"] <= 1.0
    assert [e["step"] for e in progress["evals"]] == [0, 100, 200, 300]
    assert all(0.0 <= e["trust"] <= 1.0 for e in progress["evals"][1:])
    assert "trust" in (tmp_path / "eval.csv").read_text().splitlines()[0]


@pytest.mark.parametrize("variant, expect_filter", [(None, False), ("xy-swapped", True)], ids=["polished", "imperfect"])
def test_q_filter_below_switches_the_filter_on_for_an_imperfect_controller_only(tmp_path, variant, expect_filter):
    from torchrl_rlingua.train import resolve, train
    from torchrl_rlingua.train.config import config_parser, overrides_from_namespace

    argv = ["--total-steps", "200", "--eval-interval", "200", "--eval-episodes", "5", "--learning-starts", "50",
            "--batch-size", "16", "--hidden", "32", "32", "--out", str(tmp_path), "--no-progress",
            "--q-filter-below", "0.9", *(["--controller-variant", variant] if variant else [])]
    summary = train(resolve(overrides_from_namespace(config_parser().parse_args(argv))))
    progress = json.loads((tmp_path / "progress.json").read_text())
    # The polished Reach controller solves every episode, xy-swapped about one in five (100 seeded episodes).
    assert (progress["controller_success"] >= 0.9) is (not expect_filter)
    assert summary["q_filter"] is expect_filter and progress["q_filter"] is expect_filter
