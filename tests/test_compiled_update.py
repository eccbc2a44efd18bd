"""The compiled update (`CompiledTD3Update`, ``TD3Learner(compile=...)``): same losses and gradients as
the eager TorchRL loss, no recompilation during training, schedules that take effect, checkpoints
that move between eager and compiled runs.

Compiling is slow on a loaded CPU: small networks, inductor (what training uses) for the default
configuration only, TorchDynamo with the ``aot_eager`` backend elsewhere (same traced graphs and
guards, so the same recompilations; no code generation).
"""
import pytest
import torch
from torch._dynamo.utils import counters
from torchrl.data import LazyTensorStorage, TensorDictReplayBuffer
from torchrl.objectives import SoftUpdate

from conftest import make_loss, transitions
from torchrl_rlingua.envs import make_panda_env
from torchrl_rlingua.objectives import TD3BCLoss
from torchrl_rlingua.train import builders as B
from torchrl_rlingua.train.compiled import CompiledTD3Update
from torchrl_rlingua.train.learner import TD3Learner

FAST = {"backend": "aot_eager"}


@pytest.fixture(autouse=True)
def fresh_dynamo():
    """Each test compiles from scratch (TorchDynamo caches compiled frames per code object, 8 at most)."""
    torch._dynamo.reset()
    counters.clear()
    yield
    torch._dynamo.reset()


@pytest.fixture(scope="module")
def env():
    return make_panda_env("PandaReach", seed=0)


def loss_and_grads(loss, method, td, seed):
    loss.zero_grad(set_to_none=True)
    torch.manual_seed(seed)  # the same target-policy noise on both paths
    value, meta = method(td)
    value.backward()
    grads = {k: (None if p.grad is None else p.grad.clone()) for k, p in loss.named_parameters()}
    return value.detach(), {k: v for k, v in meta.items() if k.startswith("loss_")}, grads


def assert_same(loss, eager, compiled, td, seed):
    for name in ("value_loss", "actor_loss"):
        want, want_meta, want_grads = loss_and_grads(loss, getattr(loss, name), td, seed)
        got, got_meta, got_grads = loss_and_grads(loss, getattr(compiled, name), td, seed)
        torch.testing.assert_close(got, want, rtol=1e-5, atol=1e-6, msg=name)
        for key, value in want_meta.items():
            torch.testing.assert_close(got_meta[key], value, rtol=1e-5, atol=1e-6, msg=f"{name} {key}")
        assert [k for k, g in got_grads.items() if g is not None] == [k for k, g in want_grads.items() if g is not None]
        for key, grad in want_grads.items():
            if grad is not None:
                torch.testing.assert_close(got_grads[key], grad, rtol=1e-4, atol=1e-6, msg=f"{name} {key}")


def test_same_losses_and_gradients_as_the_eager_loss_inductor(env):
    """The default run's configuration, compiled by inductor (the training path); also the warm-up call."""
    loss = make_loss(env)
    compiled = CompiledTD3Update(loss, warmup=1)
    td = transitions(64, relabel=True)
    td["controller"] = transitions(64, seed=1)
    for call in range(3):  # warm-up (uncompiled functions), compiled, compiled again
        assert_same(loss, loss, compiled, td, seed=call)
    assert compiled.compiled_calls == 4 and compiled.fallbacks == 0
    assert saved_dtypes(compiled, td) == {torch.float32}  # no boolean ReLU masks (RecomputeBoolMasks)
    assert compiled.compiled_calls == 6 and counters["stats"]["unique_graphs"] == 2


def saved_dtypes(compiled, td) -> set:
    """The dtypes of the tensors that both compiled losses save for their backward pass."""
    dtypes = set()

    def pack(tensor):
        dtypes.add(tensor.dtype)
        return tensor

    with torch.autograd.graph.saved_tensors_hooks(pack, lambda tensor: tensor):
        compiled.value_loss(td)
        compiled.actor_loss(td)
    return dtypes


@pytest.mark.parametrize("options", [
    dict(critic_uses_controller_data=True, lambda_label=0.5, normalize_q=True, action_weights=[1.0, 2.0, 0.5]),
    dict(q_filter=True, lambda_im=2.0, lambda_label=1.5, imitate_successes=True, q_target_range=(-0.5, 0.0)),
    dict(lambda_label=2.0, label_failures=True),
], ids=["controller-data-labels-normalised", "q-filter-labels-successes-bounded-targets", "labels-on-failures"])
def test_same_losses_and_gradients_with_every_loss_option(env, options):
    loss = make_loss(env, **options)
    compiled = CompiledTD3Update(loss, warmup=0, **FAST)
    td = transitions(64, relabel=True, labels=True, solved=True)
    td["controller"] = transitions(64, relabel=True, solved=True, seed=1)
    assert_same(loss, loss, compiled, td, seed=0)
    del td["controller"]  # early training: no controller data yet
    assert_same(loss, loss, compiled, td, seed=1)


def test_lambda_changes_take_effect_without_recompiling(env):
    loss = make_loss(env, lambda_label=1.0)
    compiled = CompiledTD3Update(loss, warmup=0, **FAST)
    td = transitions(64, labels=True)
    td["controller"] = transitions(64, seed=1)
    compiled.actor_loss(td)
    graphs = counters["stats"]["unique_graphs"]
    for lambda_im, lambda_label in [(0.0, 1.0), (3.0, 0.25), (0.5, 0.0), (0.0, 0.0), (1.0, 1.0)]:  # as --schedule trust
        loss.lambda_im, loss.lambda_label = lambda_im, lambda_label
        want, want_meta = loss.actor_loss(td)
        got, got_meta = compiled.actor_loss(td)
        torch.testing.assert_close(got, want, rtol=1e-5, atol=1e-6)
        torch.testing.assert_close(got_meta["loss_imitation"], want_meta["loss_imitation"], rtol=1e-5, atol=1e-6)
    assert counters["stats"]["unique_graphs"] == graphs


def buffers(n=512, llm=True):
    def buffer(td):
        rb = TensorDictReplayBuffer(storage=LazyTensorStorage(4 * n))
        if td is not None:
            rb.extend(td)
        return rb

    return buffer(transitions(n, relabel=True)), buffer(transitions(n, seed=1) if llm else None)


def make_learner(env, compile, seed=0, **kwargs):
    loss = make_loss(env, seed=seed)
    optim_actor, optim_critic = (torch.optim.Adam(p.values(True, True), lr=1e-3, fused=True)
                                 for p in (loss.actor_network_params, loss.qvalue_network_params))
    return TD3Learner(loss, optim_actor, optim_critic, SoftUpdate(loss, tau=0.005), batch_size=32, policy_delay=2,
                      compile=compile, **kwargs)


@pytest.mark.parametrize("sample_ahead", [1, 4])  # 4: each batch a slice of a larger sample
def test_recompiles_at_most_once_after_warmup(env, sample_ahead):
    learner = make_learner(env, dict(warmup=1, **FAST), sample_ahead=sample_ahead)
    rl_buffer, llm_buffer = buffers()
    _, empty_llm = buffers(llm=False)
    learner.update(rl_buffer, empty_llm, 4)  # warm-up, then both functions compiled (no controller data yet)
    graphs = counters["stats"]["unique_graphs"]
    assert graphs == 2
    for i in range(20):
        learner.loss.lambda_im = 1.0 + 0.1 * i  # a schedule
        learner.update(rl_buffer, llm_buffer, 2)  # controller data from now on: the actor's inputs change once
    assert counters["stats"]["unique_graphs"] - graphs <= 1, dict(counters["stats"])
    assert not counters["graph_break"] and not counters["recompile_limit"]
    assert counters["aot_autograd"]["total"] - graphs <= 1  # nor anything compiled behind TorchDynamo's back
    assert learner.compiled.compiled_calls > 40 and learner.compiled.fallbacks == 0


def test_checkpoints_move_between_eager_and_compiled_runs(env, tmp_path):
    rl_buffer, llm_buffer = buffers()
    eager = make_learner(env, False)
    eager.update(rl_buffer, llm_buffer, 6)

    def checkpoint(learner):
        return B.make_checkpoint(loss=learner.loss, optim_actor=learner.optim_actor, optim_critic=learner.optim_critic)

    checkpoint(eager).save(tmp_path / "eager")
    compiled = make_learner(env, dict(warmup=1, **FAST), seed=1)  # other initial weights, overwritten by the load
    checkpoint(compiled).load(tmp_path / "eager")
    torch.testing.assert_close(compiled.loss.state_dict(), eager.loss.state_dict())
    for learner in (eager, compiled):  # both continue from the same RNG state: same batches, same noise
        torch.manual_seed(7)
        learner.metrics = learner.update(rl_buffer, llm_buffer, 6)
    assert compiled.compiled.compiled_calls > 0
    assert compiled.metrics.keys() == eager.metrics.keys()
    for key, value in eager.metrics.items():
        assert compiled.metrics[key] == pytest.approx(value, rel=1e-4, abs=1e-6), key
    torch.testing.assert_close(compiled.loss.state_dict(), eager.loss.state_dict(), rtol=1e-4, atol=1e-6)
    # And back: the compiled run's checkpoint resumes eager.
    checkpoint(compiled).save(tmp_path / "compiled")
    resumed = make_learner(env, False, seed=2)
    checkpoint(resumed).load(tmp_path / "compiled")
    torch.testing.assert_close(resumed.loss.state_dict(), compiled.loss.state_dict())
    torch.testing.assert_close(resumed.optim_critic.state_dict()["state"], compiled.optim_critic.state_dict()["state"])


def test_observation_normaliser_statistics_follow_without_recompiling(env):
    """The shared InputNormalizer's statistics are module extra state, read at every call: its first
    update recompiles once (identity → z-score), later ones only change the inputs."""
    from torchrl_rlingua.models import InputNormalizer, make_td3_actor_critic, observation_keys

    normalizer = InputNormalizer(observation_keys(env))
    actor, critic = make_td3_actor_critic(env, [32, 32], normalizer=normalizer)
    loss = TD3BCLoss(actor, critic, action_spec=env.action_spec, deactivate_vmap=True)
    loss.make_value_estimator(gamma=0.98)
    compiled = CompiledTD3Update(loss, warmup=0, **FAST)
    td = transitions(64)
    td["controller"] = transitions(64, seed=1)
    for step in range(6):
        if step >= 1:
            normalizer.update(transitions(50, seed=10 + step))
        if step == 2:
            graphs = counters["stats"]["unique_graphs"]
        for name in ("value_loss", "actor_loss"):
            torch.manual_seed(step)
            want = getattr(loss, name)(td)[0]
            torch.manual_seed(step)
            torch.testing.assert_close(getattr(compiled, name)(td)[0], want, rtol=1e-5, atol=1e-6)
    assert counters["stats"]["unique_graphs"] == graphs


def test_same_losses_and_gradients_with_row_weights_from_the_data(env):
    """The competence schedule's per-row weights (``controller_competence`` on both batches) compile too."""
    loss = make_loss(env, q_filter=True, lambda_label=1.5)
    compiled = CompiledTD3Update(loss, warmup=0, **FAST)
    td = transitions(64, relabel=True, labels=True)
    td["controller"] = transitions(64, relabel=True, seed=1)
    generator = torch.Generator().manual_seed(3)
    td["controller_competence"] = torch.rand(64, 1, generator=generator)
    td["controller", "controller_competence"] = torch.rand(64, 1, generator=generator)
    assert_same(loss, loss, compiled, td, seed=0)
    _, weighted = loss.actor_loss(td)
    _, unweighted = loss.actor_loss(td.exclude("controller_competence", ("controller", "controller_competence")))
    assert weighted["loss_imitation"] < unweighted["loss_imitation"]  # the weights (all below 1) count
