import functools

import numpy as np
import torch

from conftest import make_buffers, make_small_policy
from torchrl_rlingua.collectors import DecayingBernoulliSelector, LLMMixedCollector
from torchrl_rlingua.controllers import ControllerModule
from torchrl_rlingua.controllers.panda import PANDA_CONTROLLERS
from torchrl_rlingua.data import GoalStore
from torchrl_rlingua.envs import make_panda_env, goal_reached, sparse_goal_reward


def collect_with_her(task="PandaPush", frames=600, her_ratio=0.8):
    make = functools.partial(make_panda_env, task)
    env = make(seed=0)
    _, _, policy = make_small_policy(env, sigma=0.5)
    controller = ControllerModule(PANDA_CONTROLLERS[task], env.observation_layout, env.action_layout)
    store = GoalStore(frames, env.observation_spec["desired_goal"].shape[-1])
    llm, rl = make_buffers(goal_store=store, her_ratio=her_ratio)
    collector = LLMMixedCollector(make, policy, controller, DecayingBernoulliSelector(0.5, 1.0),
                                  frames_per_batch=100, total_frames=frames, llm_buffer=llm, rl_buffer=rl,
                                  goal_store=store)
    for _ in collector:
        pass
    collector.router.flush()
    return store, llm, rl


def test_relabelled_goals_come_from_the_same_episode_and_a_later_step():
    store, llm, rl = collect_with_her()
    assert len(llm) > 100 and len(rl) > 100
    wrong_traj = earlier = relabelled = rows = 0
    for buffer in (llm, rl):
        for _ in range(20):
            batch = buffer.sample(128)
            mask = batch["her", "relabelled"].squeeze(-1)
            source = batch["her", "source"][mask]
            wrong_traj += int((store.traj_ids[source % store.capacity] != batch["collector", "traj_ids"][mask]).sum())
            earlier += int((source < batch["her", "index"][mask]).sum())
            relabelled += int(mask.sum())
            rows += mask.numel()
            torch.testing.assert_close(batch["desired_goal"][mask], store.get(source))
            torch.testing.assert_close(batch["next", "desired_goal"], batch["desired_goal"])
    assert wrong_traj == 0 and earlier == 0
    assert abs(relabelled / rows - 0.8) < 0.05


def test_reward_and_termination_are_recomputed_for_the_new_goal():
    store, llm, rl = collect_with_her()
    batch = rl.sample(512)
    achieved, goal = batch["next", "achieved_goal"], batch["desired_goal"]
    torch.testing.assert_close(batch["next", "reward"], sparse_goal_reward(achieved, goal))
    assert (batch["next", "terminated"] == goal_reached(achieved, goal)).all()
    assert (batch["next", "done"] == (batch["next", "terminated"] | batch["next", "truncated"])).all()
    # "future" includes the step itself, so some relabelled rows are successes: no stale -1 there.
    mask = batch["her", "relabelled"].squeeze(-1)
    assert (batch["next", "reward"][mask] == 0).any()


def test_reward_matches_panda_gym():
    env = make_panda_env("PandaStack", seed=0)
    task = env.base_env._env.unwrapped.task
    a = np.random.uniform(-0.1, 0.1, (500, 6)).astype(np.float32)
    d = a + np.random.normal(0, 0.04, (500, 6)).astype(np.float32)
    ours = env.goal_reward_fn(torch.from_numpy(a), torch.from_numpy(d)).squeeze(-1).numpy()
    np.testing.assert_array_equal(ours, task.compute_reward(a, d, {}))
    np.testing.assert_array_equal(ours == 0, task.is_success(a, d))
    assert 0.1 < (ours == 0).mean() < 0.9  # the threshold is exercised on both sides


def test_overwritten_goals_are_not_used():
    store = GoalStore(capacity=10, goal_dim=3)
    index, end = store.write_episode(torch.zeros(8, 3))
    store.write_episode(torch.ones(8, 3))
    assert not store.valid(index[:6]).any() and store.valid(index[6:]).all()


def test_every_routed_step_points_at_its_own_goal_and_its_episodes_last_step():
    """Episodes of 1 to 7 steps, some cut by batch boundaries, controller and policy steps mixed: each stored
    step's ("her", "index") holds its own achieved goal and ("her", "end") its episode's last one."""
    from tensordict import TensorDict
    from torchrl.data import LazyTensorStorage, TensorDictReplayBuffer

    from torchrl_rlingua.collectors.router import TransitionRouter
    from torchrl_rlingua.data.her import HER_END, HER_INDEX

    gen = torch.Generator().manual_seed(0)
    lengths = torch.randint(1, 8, (40,), generator=gen)
    tids = torch.repeat_interleave(torch.arange(40), lengths)
    n = tids.shape[0]
    last = torch.zeros(n, dtype=torch.bool)
    last[lengths.cumsum(0) - 1] = True
    achieved = torch.arange(n, dtype=torch.float32).unsqueeze(-1).expand(n, 3) + torch.tensor([0.0, 0.25, 0.5])
    steps = TensorDict({"from_controller": torch.rand(n, 1, generator=gen) < 0.3, ("collector", "traj_ids"): tids,
                        "next": {"achieved_goal": achieved, "done": last.unsqueeze(-1)}}, batch_size=[n])
    store = GoalStore(1000, 3)
    llm, rl = (TensorDictReplayBuffer(storage=LazyTensorStorage(1000)) for _ in range(2))
    router = TransitionRouter(llm, rl, goal_store=store)
    for start in range(0, n, 13):
        router.route(steps[start:start + 13])
    assert router.pending_frames == 0 and len(llm) + len(rl) == n and 0 < len(llm) < n
    stored = torch.cat([llm[:], rl[:]], 0)
    assert bool(stored["from_controller"][: len(llm)].all()) and not stored["from_controller"][len(llm):].any()
    torch.testing.assert_close(store.get(stored[HER_INDEX]), stored["next", "achieved_goal"])
    episode_last = achieved[last]  # [40, 3]: each episode's last achieved goal
    torch.testing.assert_close(store.get(stored[HER_END]), episode_last[stored["collector", "traj_ids"]])
    assert bool((store.traj_ids[stored[HER_INDEX]] == stored["collector", "traj_ids"]).all())
    assert sorted(stored[HER_INDEX].tolist()) == list(range(n))  # each store position used once


def test_writing_episodes_at_once_matches_writing_them_one_by_one():
    goals = torch.randn(9, 3)
    one_by_one, at_once = GoalStore(20, 3), GoalStore(20, 3)
    pieces = [one_by_one.write_episode(goals[a:b], tid) for tid, (a, b) in enumerate([(0, 2), (2, 7), (7, 9)])]
    index, end = at_once.write_episodes(goals, torch.tensor([2, 5, 2]), torch.tensor([0, 1, 2]))
    assert torch.equal(index, torch.cat([i for i, _ in pieces])) and torch.equal(end, torch.cat([e for _, e in pieces]))
    assert torch.equal(one_by_one.goals, at_once.goals) and torch.equal(one_by_one.traj_ids, at_once.traj_ids)
