"""`TD3Learner`'s batches: ``sample_ahead`` draws several updates' batches in one buffer sample, and
the updates see the same batches, in the same order, as with one sample per update."""
import json

import pytest
import torch
from tensordict import TensorDict
from torchrl.data import LazyTensorStorage, TensorDictReplayBuffer
from torchrl.objectives import SoftUpdate

from conftest import make_loss, transitions
from torchrl_rlingua.envs import make_panda_env
from torchrl_rlingua.train.config import TrainConfig
from torchrl_rlingua.train.learner import TD3Learner
from torchrl_rlingua.train.presets import resolve
from torchrl_rlingua.train.run_dir import config_from_json


class RowStream:
    """A replay buffer stand-in: ``sample(n)`` returns the next ``n`` rows of a fixed sequence (cycling),
    so the updates receive the same rows however many of them are drawn at once."""

    def __init__(self, rows: TensorDict):
        self.rows, self.next_row, self.sizes = rows, 0, []

    def __len__(self):
        return self.rows.shape[0]

    def sample(self, n):
        self.sizes.append(n)
        index = torch.arange(self.next_row, self.next_row + n) % len(self)
        self.next_row += n
        return self.rows[index]


def numbered(n):
    return TensorDict(row=torch.arange(n), batch_size=[n])


def learner(loss=None, **kwargs):
    if loss is None:
        return TD3Learner(None, None, None, None, batch_size=8, policy_delay=2, **kwargs)
    optim_actor, optim_critic = (torch.optim.Adam(p.values(True, True), lr=1e-3)
                                 for p in (loss.actor_network_params, loss.qvalue_network_params))
    return TD3Learner(loss, optim_actor, optim_critic, SoftUpdate(loss, tau=0.005), policy_delay=2, **kwargs)


@pytest.mark.parametrize("ahead, sizes", [(1, [8] * 7), (3, [24, 24, 8]), (64, [56])])
def test_each_update_gets_its_own_rows_from_few_samples(ahead, sizes):
    rl, llm = RowStream(numbered(1000)), RowStream(numbered(1000))
    batches = list(learner(sample_ahead=ahead).batches(rl, llm, 7))
    assert rl.sizes == sizes and llm.sizes == sizes
    assert [b.batch_size for b in batches] == [torch.Size([8])] * 7
    assert [b["controller"].batch_size for b in batches] == [torch.Size([8])] * 7
    torch.testing.assert_close(torch.cat([b["row"] for b in batches]), torch.arange(56))
    torch.testing.assert_close(torch.cat([b["controller", "row"] for b in batches]), torch.arange(56))


def test_sampling_ahead_trains_exactly_as_one_sample_per_update():
    env = make_panda_env("PandaReach", seed=0)
    rows = transitions(400, relabel=True)
    rows["controller"] = transitions(400, seed=1)
    initial = make_loss(env, seed=3).state_dict()
    trained = []
    for ahead in (1, 4):
        one = learner(make_loss(env, seed=3), batch_size=16, sample_ahead=ahead)
        torch.manual_seed(7)  # the same target-policy noise on both
        one.update(RowStream(rows.exclude("controller")), RowStream(rows["controller"]), 10)
        trained.append(one.loss.state_dict())
    env.close()
    torch.testing.assert_close(trained[1], trained[0], rtol=0, atol=0)
    assert any((trained[0][k] != initial[k]).any() for k in initial)  # and the updates did change the weights


def test_a_real_buffer_gives_full_batches_drawn_from_all_its_rows():
    rl, llm = (TensorDictReplayBuffer(storage=LazyTensorStorage(100)) for _ in range(2))
    rl.extend(numbered(100))
    llm.extend(numbered(100))
    batches = list(learner(sample_ahead=50).batches(rl, llm, 50))
    rows = torch.cat([b["row"] for b in batches])
    assert rows.shape == (400,) and len(set(rows.tolist())) > 90  # 400 draws with replacement from 100 rows
    assert {b.batch_size for b in batches} == {torch.Size([8])}


def test_sample_ahead_below_one_is_refused():
    with pytest.raises(ValueError, match="sample_ahead"):
        learner(sample_ahead=0)


def test_a_run_saved_before_sample_ahead_resumes_with_one_sample_per_update(tmp_path):
    run = tmp_path / "run"
    run.mkdir()
    saved = TrainConfig(task="PandaReach", out=str(run)).to_dict()
    saved.pop("sample_ahead")
    (run / "config.json").write_text(json.dumps(saved))
    assert resolve({"out": str(run), "resume": True}).config.sample_ahead == 1
    assert resolve({"task": "PandaReach", "out": str(tmp_path / "new")}).config.sample_ahead == 64
    assert config_from_json(saved).sample_ahead == 1  # what `rlingua report` and `rlingua eval` read back


def test_an_update_does_no_matmul_beyond_what_td3_needs():
    """benchmarks/update_flops.py counts the real update's FLOPs; they must equal TD3's minimum for the
    layers (the imitation batch and controller labels included), and the steps/s ceiling follows."""
    from conftest import load_repo_script

    script = load_repo_script("benchmarks/update_flops.py")
    result = script.main(["--task", "PandaReach", "--preset", "paper", "--collect", "150", "--updates", "2",
                          "--rounds", "1"])
    assert result["gflop_per_update"] == pytest.approx(result["td3_minimum_gflop_per_update"], rel=0.01)
    assert result["gflop_per_update"] > 0.5  # batch 256, [400, 300]: ~0.82 GFLOP
    assert result["ceiling_steps_per_s"] == pytest.approx(
        result["gemm_gflops"] / result["gflop_per_update"], rel=0.02)
