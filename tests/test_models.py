import pytest
import torch

from torchrl_rlingua.envs import make_panda_env
from torchrl_rlingua.models import make_td3_actor_critic


@pytest.fixture(scope="module")
def env():
    return make_panda_env("PandaReach", seed=0)


@pytest.mark.filterwarnings("ignore:precision=.bf16. on a CPU without")  # the warning has its own test
def test_bf16_networks_keep_float32_weights_outputs_and_gradients(env):
    torch.manual_seed(0)
    actor32, critic32 = make_td3_actor_critic(env, hidden=(64, 64))
    actor16, critic16 = make_td3_actor_critic(env, hidden=(64, 64), precision="bf16")
    actor16.load_state_dict(actor32.state_dict())
    critic16.load_state_dict(critic32.state_dict())
    td = env.fake_tensordict().expand(32).clone()
    td["observation"].normal_()
    q32 = critic32(td.clone())["state_action_value"]
    q16 = critic16(td.clone())["state_action_value"]
    assert q16.dtype == torch.float32 and q16.shape == (32, 1)
    # bf16 hidden layers: close to fp32, but really computed in lower precision.
    torch.testing.assert_close(q16, q32, atol=5e-2, rtol=5e-2)
    assert not torch.equal(q16, q32)
    q16.sum().backward()
    grads = [p.grad for p in critic16.parameters()]
    assert all(g is not None and g.dtype == torch.float32 and torch.isfinite(g).all() for g in grads)
    action = actor16(td.clone())["action"]
    assert action.dtype == torch.float32 and action.abs().max() <= 1


def test_cpu_bf16_support_is_read_from_the_cpu_flags(tmp_path):
    from torchrl_rlingua.models import cpu_has_native_bf16

    info = tmp_path / "cpuinfo"
    info.write_text("processor : 0\nflags : fpu sse avx2 fma amx_bf16 amx_tile\n")
    assert cpu_has_native_bf16(info) is True
    info.write_text("processor : 0\nflags : fpu sse avx2 fma avx512f\n")
    assert cpu_has_native_bf16(info) is False
    assert cpu_has_native_bf16(tmp_path / "missing") is None


@pytest.mark.parametrize("native", [False, True, None])
def test_bf16_warns_only_on_a_cpu_known_to_lack_native_bf16(env, monkeypatch, native):
    import warnings

    from torchrl_rlingua import models

    monkeypatch.setattr(models, "cpu_has_native_bf16", lambda: native)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        make_td3_actor_critic(env, hidden=(8,), precision="bf16")
        make_td3_actor_critic(env, hidden=(8,))  # fp32 never warns
    messages = [str(w.message) for w in caught if "bf16" in str(w.message)]
    assert len(messages) == (1 if native is False else 0)
    if messages:
        assert "AVX512-BF16" in messages[0] and "slower" in messages[0]


def test_unknown_precision_is_refused(env):
    with pytest.raises(ValueError, match="precision"):
        make_td3_actor_critic(env, precision="fp16")


def test_input_normalizer_z_scores_with_running_statistics():
    from tensordict import TensorDict
    from torchrl_rlingua.models import InputNormalizer

    torch.manual_seed(0)
    norm = InputNormalizer(["observation", "desired_goal"])
    obs = torch.randn(2000, 4) * torch.tensor([0.1, 2.0, 0.001, 1.0]) + torch.tensor([1.0, -3.0, 0.5, 0.0])
    goal = torch.randn(2000, 2) * 0.05
    x = torch.cat([obs, goal], -1)
    assert torch.equal(norm(x), x)  # identity before any update
    for chunk in TensorDict(observation=obs, desired_goal=goal, batch_size=[2000]).split(300):
        norm.update(chunk.reshape(-1, 2))  # any batch shape
    z = norm(x)
    torch.testing.assert_close(z.mean(0)[[0, 1, 3, 4, 5]], torch.zeros(5), atol=1e-4, rtol=0)
    torch.testing.assert_close(z.std(0)[[0, 1, 3, 4, 5]], torch.ones(5), atol=1e-3, rtol=0)
    assert z[:, 2].std() < 0.2  # a 1 mm spread stays small: the std is floored at eps = 1 cm
    assert norm(torch.full((1, 6), 1e3)).max() == 5.0  # clipped
    fresh = InputNormalizer(["observation", "desired_goal"])
    fresh.load_state_dict(norm.state_dict())
    torch.testing.assert_close(fresh(x), z)
    with pytest.raises(ValueError, match="features"):
        norm.update(TensorDict(observation=obs[:, :3], desired_goal=goal, batch_size=[2000]))


def test_normalizer_reaches_the_losses_target_and_ensemble_copies():
    from torchrl.objectives import TD3Loss
    from torchrl_rlingua.models import InputNormalizer, observation_keys

    env = make_panda_env("PandaReach", seed=0)
    norm = InputNormalizer(observation_keys(env))
    actor, critic = make_td3_actor_critic(env, hidden=(32, 32), normalizer=norm)
    loss = TD3Loss(actor, critic, action_spec=env.action_spec, deactivate_vmap=True)
    loss.make_value_estimator(gamma=0.9)
    td = env.fake_tensordict().expand(64).clone()
    for key in ("observation", "desired_goal", ("next", "observation"), ("next", "desired_goal")):
        td[key] = torch.randn_like(td[key]) * 0.1 + 0.5
    before_q, _ = loss.value_loss(td.clone())
    with loss.target_actor_network_params.to_module(actor):
        before_target = actor(td.clone())["action"]
    norm.update(td)
    after_q, _ = loss.value_loss(td.clone())
    with loss.target_actor_network_params.to_module(actor):
        after_target = actor(td.clone())["action"]
    # The update on the shared module changed what the target actor and both critics compute.
    assert not torch.allclose(before_target, after_target)
    assert not torch.isclose(before_q, after_q)


def test_normalizer_must_match_the_observation_keys(env):
    from torchrl_rlingua.models import InputNormalizer

    with pytest.raises(ValueError, match="in_keys"):
        make_td3_actor_critic(env, normalizer=InputNormalizer(["observation"]))
