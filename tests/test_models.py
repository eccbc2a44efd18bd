import pytest
import torch

from torchrl_rlingua.envs import make_panda_env
from torchrl_rlingua.models import make_td3_actor_critic


@pytest.fixture(scope="module")
def env():
    return make_panda_env("PandaReach", seed=0)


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


def test_unknown_precision_is_refused(env):
    with pytest.raises(ValueError, match="precision"):
        make_td3_actor_critic(env, precision="fp16")
