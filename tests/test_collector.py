import functools
import math

import pytest
import torch
from torchrl.envs.utils import ExplorationType, set_exploration_type

from conftest import make_buffers, make_small_policy
from torchrl_rlingua.collectors import DecayingBernoulliSelector, LLMMixedCollector
from torchrl_rlingua.controllers import ControllerModule
from torchrl_rlingua.controllers.panda import PANDA_CONTROLLERS
from torchrl_rlingua.data import GoalStore
from torchrl_rlingua.envs import make_panda_env
from torchrl_rlingua.evaluation import evaluate_policy

make_reach = functools.partial(make_panda_env, "PandaReach")


def build(p0, decay=1.0, total=300, fpb=100, goal_store=None, **kwargs):
    env = make_reach(seed=0)
    actor, _, policy = make_small_policy(env)
    controller = ControllerModule(PANDA_CONTROLLERS["PandaReach"], env.observation_layout, env.action_layout)
    llm, rl = make_buffers(goal_store=goal_store)
    selector = DecayingBernoulliSelector(p0, decay)
    collector = LLMMixedCollector(make_reach, policy, controller, selector, frames_per_batch=fpb, total_frames=total,
                                  llm_buffer=llm, rl_buffer=rl, goal_store=goal_store, **kwargs)
    return collector, llm, rl, actor, env


def collect_all(collector):
    batches = [b.clone() for b in collector]
    return torch.cat([b.reshape(-1) for b in batches])


@pytest.mark.parametrize("p0", [0.0, 1.0])
def test_extreme_probabilities_route_everything_to_one_buffer(p0):
    collector, llm, rl, _, _ = build(p0)
    data = collect_all(collector)
    assert data.shape[0] == 300
    assert data["from_controller"].shape == (300, 1)
    assert bool(data["from_controller"].all()) == (p0 == 1.0)
    assert (len(llm), len(rl)) == ((300, 0) if p0 == 1.0 else (0, 300))


def test_quarter_probability_routes_binomially_and_flags_match_buffers():
    collector, llm, rl, _, _ = build(0.25, total=2000, fpb=200)
    data = collect_all(collector)
    n_llm = int(data["from_controller"].sum())
    sd = math.sqrt(2000 * 0.25 * 0.75)
    assert abs(n_llm - 500) < 4 * sd
    assert len(llm) == n_llm and len(llm) + len(rl) == 2000
    assert llm[:]["from_controller"].all() and not rl[:]["from_controller"].any()
    # Stored transitions are the collected ones: the controller's actions are its own, unnoised.
    stored = llm[:]
    expected = ((stored["desired_goal"] - stored["observation"][:, :3]) / 0.05).clamp(-1, 1)
    torch.testing.assert_close(stored["action"], expected, atol=1e-5, rtol=0)


def test_labels_give_every_step_the_controllers_action():
    collector, llm, rl, _, _ = build(0.25, total=400, fpb=200, label_key="controller_action")
    collect_all(collector)
    for buffer in (llm, rl):
        stored = buffer[:]
        expected = ((stored["desired_goal"] - stored["observation"][:, :3]) / 0.05).clamp(-1, 1)
        torch.testing.assert_close(stored["controller_action"], expected, atol=1e-5, rtol=0)
        assert stored["controller_ok"].all()
    # On the controller's own steps the label is the action taken; the policy's differ from it.
    torch.testing.assert_close(llm[:]["controller_action"], llm[:]["action"])
    assert (rl[:]["controller_action"] - rl[:]["action"]).abs().max() > 0.1


def test_p_decays_per_env_step_in_process():
    collector, llm, rl, _, _ = build(0.9, decay=0.995, total=400, fpb=400)
    data = collect_all(collector)
    flags = data["from_controller"].float().squeeze(-1)
    assert collector.p == pytest.approx(0.9 * 0.995**400)
    # Per-step decay: the controller acts far more often in the first quarter than in the last.
    first, last = flags[:100].mean(), flags[-100:].mean()
    assert first > 0.6 and last < 0.35, (first, last)


def test_evaluation_never_uses_the_controller():
    collector, _, _, actor, env = build(1.0, total=100)
    calls = []
    original = collector.controller.forward
    collector.controller.forward = lambda td: calls.append(1) or original(td)
    with set_exploration_type(ExplorationType.DETERMINISTIC):
        td = collector.policy(env.reset())
    assert not calls and not td["from_controller"].any()
    evaluate_policy(env, collector.policy, episodes=1)
    assert not calls


def test_her_mode_holds_episodes_until_they_end():
    store = GoalStore(10_000, 3)
    collector, llm, rl, _, _ = build(0.25, total=120, fpb=60, goal_store=store)
    data = collect_all(collector)
    done = data["next", "done"].squeeze(-1)
    finished = int(torch.nonzero(done).max()) + 1 if done.any() else 0
    assert len(llm) + len(rl) == finished
    assert collector.router.pending_frames == 120 - finished
    assert int(store.count) == finished


def test_multiprocess_collection_routes_correctly():
    collector, llm, rl, _, _ = build(0.5, decay=0.999, total=400, fpb=100, num_collectors=2, sync=True)
    try:
        data = collect_all(collector)
    finally:
        collector.shutdown()
    assert data.shape[0] == 400
    n_llm = int(data["from_controller"].sum())
    assert len(llm) == n_llm and len(rl) == 400 - n_llm
    assert abs(n_llm - 0.5 * 400 * 0.85) < 60  # p decays 0.5 → 0.34 over the run (per batch)
    assert llm[:]["from_controller"].all() and not rl[:]["from_controller"].any()
    assert collector.p == pytest.approx(0.5 * 0.999**400)


def test_async_collection_routes_every_step_once_with_p_decaying_per_batch():
    import time

    store = GoalStore(10_000, 3)
    collector, llm, rl, _, _ = build(0.5, decay=0.999, total=400, fpb=50, goal_store=store, backend="process",
                                     num_collectors=1, sync=False)
    try:
        assert type(collector.inner).__name__ == "MultiAsyncCollector"
        batches = []
        for batch in collector:
            batches.append(batch.clone())
            time.sleep(0.05)  # a learner's updates, while the collector process steps on
        collector.router.flush()
    finally:
        collector.shutdown()
    data = torch.cat([b.reshape(-1) for b in batches])
    assert data.shape[0] == 400 and len(llm) + len(rl) == 400 and int(store.count) == 400
    assert len(llm) == int(data["from_controller"].sum()) and llm[:]["from_controller"].all()
    assert collector.p == pytest.approx(0.5 * 0.999**400)


def test_the_collector_process_acts_with_the_weights_pushed_after_each_batch():
    """The trainer's process backend (atomic shared-memory weights): weights changed in the learner reach the
    worker at the next push, so a later batch is acted by them (zeroed weights, a fixed bias: one action)."""
    from torchrl_rlingua.train import TrainConfig
    from torchrl_rlingua.train.builders import collector_backend

    env = make_reach(seed=0)
    actor, _, _ = make_small_policy(env)
    controller = ControllerModule(PANDA_CONTROLLERS["PandaReach"], env.observation_layout, env.action_layout)
    llm, rl = make_buffers()
    collector = LLMMixedCollector(make_reach, actor, controller, DecayingBernoulliSelector(0.0, 1.0), frames_per_batch=20,
                                  total_frames=200, llm_buffer=llm, rl_buffer=rl,
                                  **collector_backend(TrainConfig(backend="process", async_collection=True)))
    try:
        batches = iter(collector)
        first = next(batches)["action"]
        assert first.std(0).min() > 0  # the random initial actor: actions follow the observations
        with torch.no_grad():
            for param in actor.parameters():
                param.zero_()
            list(actor.parameters())[-1].fill_(0.5)
        collector.update_policy_weights_()
        later = [b["action"] for _, b in zip(range(3), batches)][-1]  # the batch in flight may be the old actor's
    finally:
        collector.shutdown()
    expected = actor(env.reset())["action"]
    assert torch.allclose(later, expected.expand_as(later), atol=1e-6) and not torch.allclose(first, later)


def test_per_episode_mixing_gives_each_episode_one_actor():
    collector, llm, rl, _, _ = build(0.5, total=1500, fpb=150, per_episode=True)
    data = collect_all(collector)
    episode = data["is_init"].squeeze(-1).long().cumsum(0)
    flags = data["from_controller"].squeeze(-1)
    per_episode = [flags[episode == e] for e in episode.unique()]
    assert all(f.all() or not f.any() for f in per_episode)
    shares = torch.stack([f.all() for f in per_episode]).float()
    n = len(per_episode)
    assert n > 20 and abs(shares.mean() - 0.5) < 4 * math.sqrt(0.25 / n), (n, shares.mean())
    assert len(llm) == int(flags.sum()) and len(llm) + len(rl) == 1500


def test_per_episode_mixing_without_an_init_tracker_names_it():
    from torchrl_rlingua.collectors import ControllerMixer

    env = make_reach(seed=0)
    controller = ControllerModule(PANDA_CONTROLLERS["PandaReach"], env.observation_layout, env.action_layout)
    mixer = ControllerMixer(controller, DecayingBernoulliSelector(0.5, 1.0), per_episode=True)
    td = env.reset().exclude("is_init")
    td["action"] = torch.zeros(4)
    with pytest.raises(KeyError, match="InitTracker"):
        mixer(td)


def test_batched_envs_draw_the_mix_per_env_and_route_every_step_once():
    from torchrl.envs import SerialEnv

    store = GoalStore(10_000, 3)
    batched = functools.partial(SerialEnv, 2, make_reach)
    env = make_reach(seed=0)
    _, _, policy = make_small_policy(env)
    controller = ControllerModule(PANDA_CONTROLLERS["PandaReach"], env.observation_layout, env.action_layout)
    llm, rl = make_buffers(goal_store=store)
    collector = LLMMixedCollector(batched, policy, controller, DecayingBernoulliSelector(0.5, 1.0),
                                  frames_per_batch=200, total_frames=800, llm_buffer=llm, rl_buffer=rl,
                                  goal_store=store)
    collector.set_seed(3)
    batches = [b.clone() for b in collector]
    collector.shutdown()
    assert all(b.shape == (2, 100) for b in batches)
    data = torch.cat(batches, -1)  # [2 envs, 400 steps]
    flags = data["from_controller"].squeeze(-1)
    # One draw per env and step: the two envs disagree about half the time, and each mixes.
    disagree = (flags[0] != flags[1]).float().mean()
    assert abs(disagree - 0.5) < 0.1, disagree
    assert all(abs(f.float().mean() - 0.5) < 0.1 for f in flags)
    # The envs run different episodes (seeds 3 and 4), and every step lands in one buffer or is in flight.
    assert not torch.equal(data[0, 0]["desired_goal"], data[1, 0]["desired_goal"])
    assert len(llm) + len(rl) + collector.router.pending_frames == 800
    assert len(llm) == int(flags.sum()) - int(sum(p.get("from_controller").sum() for parts in
                                                 collector.router._pending.values() for p in parts))
    assert llm[:]["from_controller"].all() and not rl[:]["from_controller"].any()
    # Episodes are stored whole: each env's steps keep their own trajectory's achieved goals.
    assert int(store.count) == len(llm) + len(rl)


def test_the_collectors_policy_matches_a_td_sequential_and_loads_its_state():
    """PolicyThenMixer computes what TensorDictSequential(policy, mixer) does, with the same state-dict keys
    (collector checkpoints written before it still load), and the controller leaves the batch unchanged."""
    from tensordict.nn import TensorDictSequential

    collector, _, _, actor, env = build(0.5)
    seq = TensorDictSequential(*collector.policy.module)
    assert list(seq.state_dict()) == list(collector.policy.state_dict())
    collector.policy.load_state_dict(seq.state_dict())
    assert collector.policy.in_keys == seq.in_keys and collector.policy.out_keys == seq.out_keys
    torch.manual_seed(0)
    td = env.rollout(40, break_when_any_done=False).reshape(-1).exclude("next", "action")
    controller_action, ok = collector.controller.actions(td)
    with set_exploration_type(ExplorationType.RANDOM):
        got = collector.policy(td.clone())
        # The actor alone: its actions are the exploration policy's before the noise.
        noiseless = type(collector.policy)(actor, collector.mixer)(td.clone())
    with torch.no_grad():
        actor_action = actor(td.clone())["action"]
    flags = got["from_controller"].squeeze(-1)
    assert flags.any() and not flags.all() and ok.all() and not got["controller_failed"].any()
    torch.testing.assert_close(got["action"][flags], controller_action[flags])
    noise = got["action"][~flags] - actor_action[~flags]
    assert 0.03 < noise.std() < 0.3  # the policy's own steps carry its exploration noise
    on = noiseless["from_controller"].squeeze(-1)
    torch.testing.assert_close(noiseless["action"][on], controller_action[on])
    torch.testing.assert_close(noiseless["action"][~on], actor_action[~on])
    before = td.clone()
    action, ok = collector.controller.actions(td)
    assert action.shape == (40, 3) and ok.all() and (td == before).all() and set(td.keys()) == set(before.keys())


class CountingPolicy(torch.nn.Module):
    def __init__(self, policy):
        super().__init__()
        self.policy, self.calls = policy, 0
        self.in_keys, self.out_keys = policy.in_keys, policy.out_keys

    def forward(self, td):
        self.calls += 1
        return self.policy(td)


@pytest.mark.parametrize("p0, controller_fails, policy_runs", [(1.0, False, False), (1.0, True, True), (0.0, False, True)])
def test_the_policy_runs_only_where_its_action_is_used(p0, controller_fails, policy_runs):
    """A step the controller takes alone skips the policy, unless the controller fails there and the policy's
    action stands in; a policy that writes more than the action always runs."""
    from torchrl_rlingua.collectors import ControllerMixer
    from torchrl_rlingua.collectors.mixed import PolicyThenMixer

    env = make_reach(seed=0)
    _, _, policy = make_small_policy(env)
    reach = PANDA_CONTROLLERS["PandaReach"]

    def failing(gripper_position, target_position):
        return [float("nan")] * 3

    controller = ControllerModule(failing if controller_fails else reach, env.observation_layout, env.action_layout)
    counting = CountingPolicy(policy)
    both = PolicyThenMixer(counting, ControllerMixer(controller, DecayingBernoulliSelector(p0, 1.0)))
    assert both.skips_unused_policy_steps
    td = env.reset()
    with set_exploration_type(ExplorationType.RANDOM):
        out = both(td.clone())
    assert counting.calls == int(policy_runs)
    assert bool(out["from_controller"].all()) == (p0 == 1.0 and not controller_fails)
    assert bool(out["controller_failed"].all()) == (p0 == 1.0 and controller_fails)
    assert out["action"].shape == (3,) and torch.isfinite(out["action"]).all()

    class WritesMore(CountingPolicy):
        def forward(self, td):
            return super().forward(td).set("loc", td["action"].clone())

    wider = WritesMore(policy)
    wider.out_keys = [*policy.out_keys, "loc"]
    both = PolicyThenMixer(wider, ControllerMixer(ControllerModule(reach, env.observation_layout, env.action_layout),
                                                  DecayingBernoulliSelector(1.0, 1.0)))
    assert not both.skips_unused_policy_steps
    with set_exploration_type(ExplorationType.RANDOM):
        out = both(td.clone())
    assert wider.calls == 1 and "loc" in out.keys() and out["from_controller"].all()
