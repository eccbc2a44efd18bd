"""LLMMixedCollector on TorchRL's Ray backend: a local Ray instance with two collector workers."""
import functools

import pytest
import torch

ray = pytest.importorskip("ray", reason="Ray is the distributed extra: pip install 'torchrl-rlingua[distributed]'")

from conftest import make_small_policy  # noqa: E402
from torchrl.data import LazyTensorStorage, TensorDictReplayBuffer  # noqa: E402

from torchrl_rlingua.collectors import DecayingBernoulliSelector, LLMMixedCollector  # noqa: E402
from torchrl_rlingua.controllers import ControllerModule, load_task_controller  # noqa: E402
from torchrl_rlingua.data import GoalRelabel, GoalStore  # noqa: E402
from torchrl_rlingua.envs import make_task_env  # noqa: E402
from torchrl_rlingua.tasks import goal_reached, sparse_goal_reward  # noqa: E402

P0, DECAY, FPB = 0.5, 0.995, 50


# A factory the workers can import (a function of this test module would not unpickle there).
make_env = functools.partial(make_task_env, "PandaReach", seed=0)


@pytest.fixture(scope="module")
def local_ray(monkeypatch_module):
    # Ray starts its workers at nice 15 by default: on a machine loaded by other jobs they then get
    # ~2 % of a core and the test stalls at the workers' start (measured: no batch in 7 minutes).
    monkeypatch_module.setenv("RAY_worker_niceness", "0")
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False, configure_logging=False)
    yield
    ray.shutdown()


@pytest.fixture(scope="module")
def monkeypatch_module():
    with pytest.MonkeyPatch.context() as mp:
        yield mp


def build(total):
    env = make_env()
    controller = ControllerModule(load_task_controller("PandaReach"), env.observation_layout, env.action_layout)
    _, _, policy = make_small_policy(env)
    store = GoalStore(4 * total, 3)
    relabel = GoalRelabel(store, sparse_goal_reward, goal_reached, her_ratio=1.0)
    llm, rl = (TensorDictReplayBuffer(storage=LazyTensorStorage(2 * total), transform=relabel) for _ in range(2))
    collector = LLMMixedCollector(make_env, policy, controller, DecayingBernoulliSelector(P0, DECAY),
                                  frames_per_batch=FPB, total_frames=total, llm_buffer=llm, rl_buffer=rl,
                                  goal_store=store, backend="ray", num_collectors=2, sync=True)
    return collector, llm, rl, store


def test_ray_workers_mix_route_relabel_and_resume(local_ray):
    collector, llm, rl, store = build(total=400)
    batches = []
    for batch in collector:
        batches.append(batch)
        if len(batches) == 4:
            break
    state = collector.state_dict()
    collector.shutdown()
    frames = sum(b.numel() for b in batches)
    assert frames == 200 and all(b.shape == (2, FPB // 2) for b in batches)  # both workers, every batch

    # every transition lands in exactly one buffer (the last episodes are still in flight)
    router = collector.router
    assert router.routed_llm + router.routed_rl + router.pending_frames == frames
    assert (len(llm), len(rl)) == (router.routed_llm, router.routed_rl) and len(llm) > 0 and len(rl) > 0
    assert llm[:]["from_controller"].all() and not rl[:]["from_controller"].any()
    flags = torch.cat([b["from_controller"].reshape(-1) for b in batches])
    assert int(flags.sum()) == router.routed_llm + int(sum(
        part.get("from_controller").sum() for parts in router._pending.values() for part in parts))

    # episodes of the two workers stay apart (their traj ids collide on Ray): each stored episode is
    # one trajectory, and both workers' episodes are there
    count = int(store.count)
    ids = store.traj_ids[:count]
    assert {int(i) % 2 for i in ids.unique()} == {0, 1}
    sample = rl.sample(256)
    source = sample.get(("her", "source"))
    relabelled = source >= 0
    index = sample.get(("her", "index"))
    assert relabelled.any()
    assert (store.traj_ids[source[relabelled] % store.capacity] == store.traj_ids[index[relabelled] % store.capacity]).all()
    assert (source[relabelled] >= index[relabelled]).all()

    # p decays with the frames of all workers
    assert collector.p == pytest.approx(P0 * DECAY**frames)

    # a resume continues the schedule, and the workers act with the restored p
    resumed, _, _, _ = build(total=400)
    resumed.load_state_dict(state)
    assert resumed.p == pytest.approx(P0 * DECAY**frames) and resumed.frames == frames
    more = next(iter(resumed))
    assert resumed.p == pytest.approx(P0 * DECAY**(frames + more.numel()))
    resumed.shutdown()
