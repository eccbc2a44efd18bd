"""WeightAverage: an EMA of an actor's weights used for evaluation."""
import pytest
import torch
from tensordict import TensorDict
from tensordict.nn import TensorDictModule
from torchrl.checkpoint import Checkpoint

from torchrl_rlingua.averaging import WeightAverage


def make_net():
    return TensorDictModule(torch.nn.Linear(2, 1), in_keys=["x"], out_keys=["y"])


def test_average_follows_the_closed_form_and_applies_without_touching_the_live_weights():
    net = make_net()
    live = TensorDict.from_module(net)
    start = live.data.clone()
    avg = WeightAverage(live, tau=0.25)
    with torch.no_grad():
        for p in net.parameters():
            p.add_(1.0)
    avg.update(live)
    avg.update(live)
    expected = start + 1.0 * (1 - 0.75 ** 2)  # two steps of lerp towards start + 1
    torch.testing.assert_close(avg.average["module", "weight"].data, expected["module", "weight"])
    x = TensorDict(x=torch.ones(4, 2), batch_size=[4])
    with avg.applied_to(net):
        y_avg = net(x.clone())["y"]
    w, b = expected["module", "weight"], expected["module", "bias"]
    torch.testing.assert_close(y_avg, x["x"] @ w.T + b)
    torch.testing.assert_close(net.module.weight.data, start["module", "weight"] + 1.0)  # live weights back


def test_average_is_checkpointed(tmp_path):
    net = make_net()
    avg = WeightAverage(TensorDict.from_module(net), tau=0.5)
    with torch.no_grad():
        net.module.weight.mul_(3.0)
    avg.update(TensorDict.from_module(net))
    Checkpoint(average=avg).save(tmp_path)
    fresh = WeightAverage(TensorDict.from_module(make_net()), tau=0.5)
    Checkpoint(average=fresh).load(tmp_path)
    torch.testing.assert_close(fresh.average.data, avg.average.data)


def test_tau_out_of_range_is_refused():
    with pytest.raises(ValueError, match="tau"):
        WeightAverage(TensorDict.from_module(make_net()), tau=0.0)
