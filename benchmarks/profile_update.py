"""Time the pieces of one RLingua/TD3 update in isolation (PandaReach, batch 256, [400, 300] MLPs).

    python benchmarks/profile_update.py [--threads 1] [--precision bf16] [--cprofile] [--actor-hidden 512 512 512]

Fills both HER buffers with 2 000 mixed-collector steps, then reports ms per call of: a full update
(critic step every call, actor + target step every second), the two buffer samples with HER, the
critic step, the actor step and the target update. ``--cprofile`` adds the top functions by own time.
"""
from __future__ import annotations

import argparse
import cProfile
import pstats
import time

import torch
from torchrl.data import LazyTensorStorage, TensorDictReplayBuffer
from torchrl.objectives import SoftUpdate

from torchrl_rlingua.collectors import DecayingBernoulliSelector, LLMMixedCollector
from torchrl_rlingua.controllers import ControllerModule
from torchrl_rlingua.data import GoalRelabel, GoalStore
from torchrl_rlingua.envs import load_task_controller, make_task_env
from torchrl_rlingua.models import make_exploration_policy, make_td3_actor_critic
from torchrl_rlingua.objectives import TD3BCLoss, sample_mixed_batch


def ms_per_call(fn, n: int = 200) -> float:
    for i in range(20):
        fn(i)
    started = time.perf_counter()
    for i in range(n):
        fn(i)
    return (time.perf_counter() - started) / n * 1e3


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--threads", type=int, default=1)
    p.add_argument("--precision", choices=["fp32", "bf16"], default="fp32")
    p.add_argument("--cprofile", action="store_true")
    p.add_argument("--actor-hidden", type=int, nargs="+", default=None,
                   help="the actor's hidden sizes (default: the critics', 400 300)")
    args = p.parse_args(argv)
    torch.set_num_threads(args.threads)

    task = "PandaReach"
    env = make_task_env(task, seed=0)
    controller = ControllerModule(load_task_controller(task), env.observation_layout, env.action_layout)
    actor, critic = make_td3_actor_critic(env, precision=args.precision, actor_hidden=args.actor_hidden)
    store = GoalStore(10_000, 3)
    relabel = GoalRelabel(store, env.goal_reward_fn, env.goal_success_fn)
    llm_buffer, rl_buffer = (TensorDictReplayBuffer(storage=LazyTensorStorage(10_000), transform=relabel)
                             for _ in range(2))
    collector = LLMMixedCollector(lambda: make_task_env(task, seed=0), make_exploration_policy(actor, env.action_spec),
                                  controller, DecayingBernoulliSelector(0.25, 1.0), frames_per_batch=50,
                                  total_frames=2000, llm_buffer=llm_buffer, rl_buffer=rl_buffer, goal_store=store)
    for _ in collector:
        pass
    loss = TD3BCLoss(actor, critic, action_spec=env.action_spec, lambda_im=1.0, deactivate_vmap=True)
    loss.make_value_estimator(gamma=0.975)
    target_update = SoftUpdate(loss, tau=0.005)
    optim_actor = torch.optim.Adam(loss.actor_network_params.values(True, True), lr=1e-3, fused=True)
    optim_critic = torch.optim.Adam(loss.qvalue_network_params.values(True, True), lr=1e-3, fused=True)
    td = sample_mixed_batch(rl_buffer, llm_buffer, 256)

    def step(value: torch.Tensor, optim) -> None:
        optim.zero_grad()
        value.backward()
        optim.step()

    def critic_step(_i, batch=td):
        step(loss.value_loss(batch)[0], optim_critic)

    def actor_step(_i, batch=td):
        step(loss.actor_loss(batch)[0], optim_actor)

    def update(i):
        batch = sample_mixed_batch(rl_buffer, llm_buffer, 256)
        critic_step(i, batch)
        if i % 2 == 0:
            actor_step(i, batch)
            target_update.step()

    print(f"threads={args.threads} precision={args.precision} (ms per call)")
    for name, fn in (("update", update), ("sample both buffers + HER", lambda i: sample_mixed_batch(
            rl_buffer, llm_buffer, 256)), ("critic step", critic_step), ("actor step", actor_step),
                     ("target update", lambda i: target_update.step())):
        print(f"  {name}: {ms_per_call(fn):.2f}")
    if args.cprofile:
        profile = cProfile.Profile()
        profile.runcall(lambda: [update(i) for i in range(200)])
        pstats.Stats(profile).sort_stats("tottime").print_stats(20)


if __name__ == "__main__":
    main()
