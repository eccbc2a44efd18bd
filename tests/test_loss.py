import subprocess
import sys

import pytest
import torch
from tensordict import TensorDict
from torchrl.objectives import SoftUpdate
from torchrl.objectives import TD3BCLoss as OfflineTD3BCLoss

from conftest import make_small_policy
from torchrl_rlingua.envs import make_panda_env
from torchrl_rlingua.objectives import ImitationLoss, TD3BCLoss, sample_mixed_batch


def fake_batch(n=64, obs_dim=6, goal_dim=3, act_dim=3):
    def part():
        return TensorDict(
            observation=torch.randn(n, obs_dim), desired_goal=torch.randn(n, goal_dim),
            action=torch.rand(n, act_dim) * 2 - 1,
            next=TensorDict(observation=torch.randn(n, obs_dim), desired_goal=torch.randn(n, goal_dim),
                            reward=-torch.ones(n, 1), done=torch.zeros(n, 1, dtype=torch.bool),
                            terminated=torch.zeros(n, 1, dtype=torch.bool), batch_size=[n]),
            batch_size=[n])

    td = part()
    td["controller"] = part()
    return td


@pytest.fixture
def nets():
    env = make_panda_env("PandaReach", seed=0)
    actor, critic, _ = make_small_policy(env)
    return env, actor, critic


def test_is_not_torchrl_offline_td3bc(nets):
    env, actor, critic = nets
    loss = TD3BCLoss(actor, critic, action_spec=env.action_spec)
    assert not isinstance(loss, OfflineTD3BCLoss)
    assert "offline" in TD3BCLoss.__doc__


def test_outputs_the_three_losses_separately(nets):
    env, actor, critic = nets
    loss = TD3BCLoss(actor, critic, action_spec=env.action_spec, lambda_im=2.0)
    loss.make_value_estimator(gamma=0.975)
    out = loss(fake_batch())
    for key in ("loss_actor", "loss_qvalue", "loss_imitation"):
        assert out[key].shape == () and torch.isfinite(out[key])
    td = fake_batch()
    with torch.no_grad():
        pred = actor(td["controller"].select("observation", "desired_goal"))["action"]
    expected = 2.0 * (pred - td["controller", "action"]).pow(2).sum(-1).mean()
    torch.testing.assert_close(loss(td)["loss_imitation"].detach(), expected)


def test_imitation_gradient_pulls_the_actor_and_leaves_the_critic_alone(nets):
    env, actor, critic = nets
    loss = TD3BCLoss(actor, critic, action_spec=env.action_spec, lambda_im=1.0)
    td = fake_batch()
    imitation = loss.imitation_loss(td)
    imitation.backward()
    actor_grads = [p.grad for p in loss.actor_network_params.values(True, True)]
    critic_grads = [p.grad for p in loss.qvalue_network_params.values(True, True)]
    assert all(g is not None and g.abs().sum() > 0 for g in actor_grads)
    assert all(g is None or g.abs().sum() == 0 for g in critic_grads)

    # A few steps on the imitation term alone bring pi(s) to the controller's actions.
    optim = torch.optim.Adam(loss.actor_network_params.values(True, True), lr=1e-2)
    before = loss.imitation_loss(td).item()
    for _ in range(200):
        optim.zero_grad()
        loss.imitation_loss(td).backward()
        optim.step()
    assert loss.imitation_loss(td).item() < 0.3 * before


@pytest.mark.parametrize("uses_ctrl", [False, True])
def test_critic_data_option(nets, uses_ctrl):
    env, actor, critic = nets
    loss = TD3BCLoss(actor, critic, action_spec=env.action_spec, critic_uses_controller_data=uses_ctrl)
    loss.make_value_estimator(gamma=0.975)
    td = fake_batch()
    torch.manual_seed(1)  # the same target-policy noise for both calls
    base, _ = loss.value_loss(td)
    # Make the controller batch wildly different: the critic loss changes only if it is used.
    td["controller", "next", "reward"] = torch.full((64, 1), 100.0)
    torch.manual_seed(1)
    changed, meta = loss.value_loss(td)
    assert (not torch.isclose(base, changed)) == uses_ctrl
    assert meta["td_error"].shape[-1] == 64


def test_works_with_soft_update_and_td_lambda(nets):
    env, actor, critic = nets
    loss = TD3BCLoss(actor, critic, action_spec=env.action_spec)
    loss.make_value_estimator(gamma=0.9)
    updater = SoftUpdate(loss, tau=0.5)
    target_before = loss.target_actor_network_params.clone()
    opt = torch.optim.Adam(loss.actor_network_params.values(True, True), lr=1e-2)
    loss_a, meta = loss.actor_loss(fake_batch())
    assert "loss_imitation" in meta
    loss_a.backward()
    opt.step()
    updater.step()
    assert (loss.target_actor_network_params != target_before).any()


def test_missing_controller_batch_gives_zero_imitation(nets):
    env, actor, critic = nets
    loss = TD3BCLoss(actor, critic, action_spec=env.action_spec)
    loss.make_value_estimator(gamma=0.975)
    out = loss(fake_batch().exclude("controller"))
    assert out["loss_imitation"] == 0


def test_imitation_loss_composes_with_another_loss(nets):
    env, actor, _ = nets
    imitation = ImitationLoss(actor, lambda_im=0.5)
    td = fake_batch()
    out = imitation(td)
    out["loss_imitation"].backward()
    assert next(actor.parameters()).grad is not None  # shares the actor's parameters


def test_sample_mixed_batch_falls_back_to_controller_data():
    from conftest import make_buffers

    llm, rl = make_buffers(capacity=100)
    with pytest.raises(RuntimeError, match="empty"):
        sample_mixed_batch(rl, llm, 8)
    data = fake_batch(10).exclude("controller")
    llm.extend(data.clone())
    batch = sample_mixed_batch(rl, llm, 8)
    assert batch.shape == (8,) and batch["controller"].shape == (8,)
    rl.extend(data.clone())
    llm.empty()
    assert "controller" not in sample_mixed_batch(rl, llm, 8).keys()


def test_q_filter_imitates_only_where_the_critic_prefers_the_controller(nets):
    env, actor, critic = nets
    loss = TD3BCLoss(actor, critic, action_spec=env.action_spec, q_filter=True)
    td = fake_batch()
    weight = loss._q_filter_weight(td["controller"])
    assert weight.shape == (64,) and set(weight.unique().tolist()) <= {0.0, 1.0}
    with torch.no_grad():
        ctrl = td["controller"].select("observation", "desired_goal", "action")
        pol = actor(td["controller"].select("observation", "desired_goal").clone())
        with loss.qvalue_network_params[0].to_module(critic):  # the loss's first critic
            q_ctrl = critic(ctrl.clone())["state_action_value"].squeeze(-1)
            q_pol = critic(pol.clone())["state_action_value"].squeeze(-1)
    torch.testing.assert_close(weight, (q_ctrl > q_pol).float())
    plain = TD3BCLoss(actor, critic, action_spec=env.action_spec)
    with torch.no_grad():
        pred = actor(td["controller"].select("observation", "desired_goal"))["action"]
    err = (pred - td["controller", "action"]).pow(2).sum(-1)
    torch.testing.assert_close(loss.imitation_loss(td).detach(), (err * weight).mean())
    torch.testing.assert_close(plain.imitation_loss(td).detach(), err.mean())



def test_q_filter_gates_the_labels_row_by_row(nets):
    """With the Q-filter a label counts only where Q₁(s, label) > Q₁(s, π(s)), in the mean's numerator."""
    env, actor, critic = nets
    loss = TD3BCLoss(actor, critic, action_spec=env.action_spec, lambda_label=0.5, q_filter=True)
    td = fake_batch()
    td["controller_action"] = torch.rand(64, 3) * 2 - 1
    ok = torch.arange(64) % 2 == 0
    td["controller_ok"] = ok.unsqueeze(-1)
    with torch.no_grad():
        pol = actor(td.select("observation", "desired_goal").clone())
        labelled = td.select("observation", "desired_goal").clone()
        labelled["action"] = td["controller_action"]
        with loss.qvalue_network_params[0].to_module(critic):
            q_label = critic(labelled)["state_action_value"].squeeze(-1)
            q_pol = critic(pol.clone())["state_action_value"].squeeze(-1)
    prefer = (q_label > q_pol).float()
    assert 0 < prefer[ok].sum() < ok.sum()  # the test can tell gated rows from kept ones
    err = (pol["action"] - td["controller_action"]).pow(2).sum(-1)
    expected = 0.5 * (err * prefer)[ok].sum() / ok.sum()
    torch.testing.assert_close(loss.label_loss(td).detach(), expected)
    _, metadata = loss.actor_loss(td)
    torch.testing.assert_close(metadata["loss_label"], expected)
    loss.q_filter = False
    torch.testing.assert_close(loss.label_loss(td).detach(), 0.5 * err[ok].mean())

@pytest.mark.parametrize("options", [dict(), dict(q_filter=True, lambda_label=0.5)], ids=["plain", "q_filter"])
def test_fused_actor_loss_matches_torchrl_td3_actor_loss_plus_imitation(nets, options):
    """The lean actor path (one actor call, first critic only) gives TorchRL's value and gradients."""
    env, actor, critic = nets
    loss = TD3BCLoss(actor, critic, action_spec=env.action_spec, lambda_im=0.7, deactivate_vmap=True, **options)
    td = fake_batch()
    td["controller_action"] = torch.rand(64, 3) * 2 - 1
    td["controller_ok"] = (torch.arange(64) % 2 == 0).unsqueeze(-1)

    def grads(total):
        params = list(loss.actor_network_params.values(True, True))
        return torch.autograd.grad(total, params)

    fused, metadata = loss.actor_loss(td)
    rl = td.exclude("controller")
    reference = TD3BCLoss.__mro__[1].actor_loss(loss, rl)[0] + loss.imitation_loss(td) + loss.label_loss(rl)
    torch.testing.assert_close(fused, reference)
    for g_fused, g_ref in zip(grads(fused), grads(reference)):
        torch.testing.assert_close(g_fused, g_ref)
    assert metadata["loss_imitation"] > 0
    # The critics get no gradient from the actor loss.
    assert all(p.grad is None for p in loss.qvalue_network_params.values(True, True))


def test_imitation_skips_hindsight_relabelled_rows(nets):
    """A controller action is a label for the goal it was chosen for, not for a relabelled one."""
    env, actor, critic = nets
    loss = TD3BCLoss(actor, critic, action_spec=env.action_spec, lambda_im=1.0, deactivate_vmap=True)
    td = fake_batch()
    relabelled = torch.arange(64) % 4 != 0  # 3 of 4 rows relabelled, as with her_ratio 0.8
    td["controller", "her", "relabelled"] = relabelled.unsqueeze(-1)
    with torch.no_grad():
        pred = actor(td["controller"].select("observation", "desired_goal"))["action"]
    err = (pred - td["controller", "action"]).pow(2).sum(-1)
    expected = err[~relabelled].mean()
    torch.testing.assert_close(loss.imitation_loss(td).detach(), expected)
    torch.testing.assert_close(loss.actor_loss(td)[1]["loss_imitation"], expected)  # the fused path
    torch.testing.assert_close(ImitationLoss(actor)(td)["loss_imitation"].detach(), expected)
    # Changing a relabelled row's target changes nothing.
    td["controller", "action"][relabelled] = 0.0
    torch.testing.assert_close(loss.imitation_loss(td).detach(), expected)


def test_label_term_pulls_the_actor_toward_labels_on_rl_rows_only(nets):
    env, actor, critic = nets
    loss = TD3BCLoss(actor, critic, action_spec=env.action_spec, lambda_im=1.0, lambda_label=0.5,
                     deactivate_vmap=True)
    td = fake_batch()
    td["controller_action"] = torch.rand(64, 3) * 2 - 1
    ok = torch.arange(64) % 2 == 0
    td["controller_ok"] = ok.unsqueeze(-1)
    td["her", "relabelled"] = (torch.arange(64) % 3 == 0).unsqueeze(-1)
    with torch.no_grad():
        pred = actor(td.select("observation", "desired_goal"))["action"]
    keep = ok & ~td["her", "relabelled"].squeeze(-1)
    expected = 0.5 * (pred - td["controller_action"]).pow(2).sum(-1)[keep].mean()
    total, metadata = loss.actor_loss(td)
    torch.testing.assert_close(metadata["loss_label"], expected)
    loss.lambda_label = 0.0
    torch.testing.assert_close(total.detach(), loss.actor_loss(td)[0].detach() + expected)
    loss.lambda_label = 0.5
    # Its gradient moves the actor toward the labels.
    label_only = loss.label_loss(td)
    label_only.backward()
    assert any(p.grad is not None and p.grad.abs().sum() > 0 for p in loss.actor_network_params.values(True, True))
    assert all(p.grad is None for p in loss.qvalue_network_params.values(True, True))


def test_normalize_q_gives_the_actor_term_unit_scale(nets):
    """TD3+BC-style: −Q₁/mean|Q₁| whatever the critic's scale, so λ weighs imitation against a unit term."""
    env, actor, critic = nets
    td = fake_batch()
    losses = {}
    for normalize in (False, True):
        loss = TD3BCLoss(actor, critic, action_spec=env.action_spec, lambda_im=0.0, normalize_q=normalize,
                         deactivate_vmap=True)
        with torch.no_grad():  # a critic whose values are ~ -40, like sparse-reward returns
            last_bias = [k for k in loss.qvalue_network_params.keys(True, True) if k[-1] == "bias"][-1]
            loss.qvalue_network_params[last_bias].fill_(-40.0)
        total, metadata = loss.actor_loss(td)
        q1 = metadata["state_action_value_actor"][0]
        losses[normalize] = (total, q1, loss(td.clone())["loss_actor"])
    raw, q1_raw, _ = losses[False]
    scaled, q1, from_forward = losses[True]
    torch.testing.assert_close(raw, -q1_raw.mean())
    torch.testing.assert_close(scaled, -q1.mean() / q1.abs().mean())
    torch.testing.assert_close(from_forward, scaled)
    assert raw.item() > 30 and scaled.item() == pytest.approx(1.0, abs=0.05)


def test_action_weights_scale_each_dimension_of_the_imitation_and_label_terms(nets):
    env, actor, critic = nets
    weights = torch.tensor([1.0, 0.0, 100.0])
    loss = TD3BCLoss(actor, critic, action_spec=env.action_spec, lambda_im=1.0, lambda_label=0.5,
                     action_weights=weights.tolist(), deactivate_vmap=True)
    td = fake_batch()
    td["controller_action"] = torch.rand(64, 3) * 2 - 1
    td["controller_ok"] = torch.ones(64, 1, dtype=torch.bool)
    with torch.no_grad():
        pred_rl = actor(td.select("observation", "desired_goal"))["action"]
        pred_ctrl = actor(td["controller"].select("observation", "desired_goal"))["action"]
    imitation = ((pred_ctrl - td["controller", "action"]).pow(2) * weights).sum(-1).mean()
    label = 0.5 * ((pred_rl - td["controller_action"]).pow(2) * weights).sum(-1).mean()
    _, metadata = loss.actor_loss(td)  # the fused path
    torch.testing.assert_close(metadata["loss_label"], label)
    torch.testing.assert_close(metadata["loss_imitation"], imitation + label)
    torch.testing.assert_close(loss.imitation_loss(td).detach(), imitation)  # the unfused path
    assert "action_weights" not in loss.state_dict()  # checkpoints stay loadable without the option


@pytest.mark.parametrize("weights", [[1.0, 1.0], [1.0, -1.0, 1.0]])
def test_action_weights_of_the_wrong_length_or_sign_are_refused(nets, weights):
    env, actor, critic = nets
    with pytest.raises(ValueError, match="one per action dimension"):
        TD3BCLoss(actor, critic, action_spec=env.action_spec, action_weights=weights)


def test_imports_after_a_td3loss_was_built():
    # tensordict turns TD3Loss.out_keys into a property at the first TD3Loss(...): importing
    # TD3BCLoss after that used to fail with "Value after * must be an iterable, not property".
    code = (
        "import torch; from torchrl.modules import Actor, ValueOperator; from torchrl.objectives import TD3Loss\n"
        "from torchrl.data import Bounded\n"
        "actor = Actor(torch.nn.Linear(3, 2), in_keys=['observation'])\n"
        "class Q(torch.nn.Module):\n"
        "    def forward(self, o, a): return torch.cat([o, a], -1).sum(-1, keepdim=True)\n"
        "TD3Loss(actor, ValueOperator(Q(), in_keys=['observation', 'action']), action_spec=Bounded(-1, 1, (2,)))\n"
        "from torchrl_rlingua.objectives import TD3BCLoss\n"
        "assert TD3BCLoss.out_keys[-1] == 'loss_imitation'\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_q_target_range_clamps_the_critics_targets_and_refuses_other_estimators(nets):
    """A target critic that overestimates (Q = 50 where the returns are at most 1) gives targets of 50 and a
    huge critic loss unbounded; with q_target_range (0, 1) the targets are clamped to 1 and the loss follows."""
    from torchrl.objectives import ValueEstimators

    env, actor, critic = nets
    td = fake_batch()
    td["next", "reward"] = torch.zeros(64, 1)
    losses = {}
    for bounds in (None, (0.0, 1.0)):
        loss = TD3BCLoss(actor, critic, action_spec=env.action_spec, q_target_range=bounds)
        loss.make_value_estimator(gamma=0.96)
        with torch.no_grad():
            for key, value in loss.target_qvalue_network_params.items(True, True):
                value.zero_()
                if key[-1] == "bias":
                    value.fill_(50.0)  # the last layer's bias is the critic's output: Q = 50 everywhere
        value_loss, meta = loss.value_loss(td)
        losses[bounds] = (value_loss.item(), meta["target_value"])
    unbounded, clamped = losses[None], losses[(0.0, 1.0)]
    torch.testing.assert_close(unbounded[1], torch.full_like(unbounded[1], 0.96 * 50.0))
    torch.testing.assert_close(clamped[1], torch.ones_like(clamped[1]))
    assert clamped[0] < unbounded[0] / 100
    with pytest.raises(ValueError, match="low < high"):
        TD3BCLoss(actor, critic, action_spec=env.action_spec, q_target_range=(1.0, 0.0))
    for weights in ({"lambda_im": -1.0}, {"lambda_label": float("nan")}, {"lambda_residual": float("-inf")}):
        with pytest.raises(ValueError, match="must be >= 0"):
            TD3BCLoss(actor, critic, action_spec=env.action_spec, **weights)
    loss = TD3BCLoss(actor, critic, action_spec=env.action_spec, q_target_range=(0.0, 1.0))
    with pytest.raises(ValueError, match="needs TD\\(0\\) targets"):
        loss.make_value_estimator(ValueEstimators.TDLambda, gamma=0.9, lmbda=0.95)


def test_the_trainer_builds_the_bounded_targets_from_its_config(nets):
    from torchrl_rlingua.objectives.td3_bc import BoundedTD0Estimator
    from torchrl_rlingua.train import TrainConfig
    from torchrl_rlingua.train.builders import make_loss

    env, actor, critic = nets
    loss, _ = make_loss(TrainConfig(q_target_range=[-25.0, 0.0], gamma=0.96), actor, critic, env)
    assert isinstance(loss.value_estimator, BoundedTD0Estimator) and loss.value_estimator.target_range == (-25.0, 0.0)
    loss, _ = make_loss(TrainConfig(), actor, critic, env)
    assert not isinstance(loss.value_estimator, BoundedTD0Estimator)
