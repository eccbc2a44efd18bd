"""Time the pieces of one RLingua/TD3 update in isolation (PandaReach, batch 256, [400, 300] MLPs).

    python benchmarks/profile_update.py [--threads 1] [--precision bf16] [--cprofile] [--actor-hidden 512 512 512] [--compiled]

Fills both HER buffers with 2 000 mixed-collector steps, then reports ms per call of: a full update
(critic step every call, actor + target step every second), the two buffer samples with HER, the
critic step, the actor step and the target update. ``--cprofile`` adds the top functions by own time.
``--bare-critic`` also times a bare critic step on deep copies of the very same modules and batch
(plain tensors, no TensorDict, no functional parameters) and the cost of putting TorchRL's
functional parameters into the critic: the loss module's Python overhead over the compute.
``--compiled`` also times the full update eager vs compiled (``TD3Learner(compile=True)``'s
:class:`~torchrl_rlingua.train.compiled.CompiledTD3Update`), alternating ``--rounds`` times in this
process (a loaded machine slows both alike), and reports the medians and their ratio.
"""
from __future__ import annotations

import argparse
import copy
import cProfile
import json
import pstats
import statistics
import time

import torch
from torchrl.data import LazyTensorStorage, TensorDictReplayBuffer
from torchrl.objectives import SoftUpdate

from torchrl_rlingua.collectors import DecayingBernoulliSelector, LLMMixedCollector
from torchrl_rlingua.controllers import ControllerModule
from torchrl_rlingua.data import GoalRelabel, GoalStore
from torchrl_rlingua.controllers import load_task_controller
from torchrl_rlingua.envs import make_task_env
from torchrl_rlingua.models import make_exploration_policy, make_td3_actor_critic
from torchrl_rlingua.objectives import TD3BCLoss, sample_mixed_batch
from torchrl_rlingua.train.compiled import CompiledTD3Update


def ms_per_call(fn, n: int = 200, warm: int = 20) -> float:
    for i in range(warm):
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
    p.add_argument("--bare-critic", action="store_true",
                   help="also time a bare critic step with the same modules, and the parameter swap")
    p.add_argument("--compiled", action="store_true",
                   help="also time the full update eager vs compiled, alternating --rounds times")
    p.add_argument("--rounds", type=int, default=20, help="rounds of eager/compiled timings (--compiled)")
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

    def critic_step(_i, batch=td, losses=loss):
        step(losses.value_loss(batch)[0], optim_critic)

    def actor_step(_i, batch=td, losses=loss):
        step(losses.actor_loss(batch)[0], optim_actor)

    def update(i, losses=loss):
        batch = sample_mixed_batch(rl_buffer, llm_buffer, 256)
        critic_step(i, batch, losses)
        if i % 2 == 0:
            actor_step(i, batch, losses)
            target_update.step()

    print(f"threads={args.threads} precision={args.precision} (ms per call)")
    for name, fn in (("update", update), ("sample both buffers + HER", lambda i: sample_mixed_batch(
            rl_buffer, llm_buffer, 256)), ("critic step", critic_step), ("actor step", actor_step),
                     ("target update", lambda i: target_update.step())):
        print(f"  {name}: {ms_per_call(fn):.2f}")
    if args.bare_critic:
        for name, fn in bare_critic_timings(loss, actor, critic, td.exclude("controller")).items():
            print(f"  {name}: {ms_per_call(fn):.2f}")
    if args.compiled:
        compiled = CompiledTD3Update(loss)
        started = time.perf_counter()
        for i in range(4):
            update(i, compiled)  # warm-up, then compiling
        print(f"  compiling (first 4 updates): {time.perf_counter() - started:.1f} s")
        runs = {"eager": [], "compiled": []}
        cpu = {"eager": [], "compiled": []}
        for _ in range(args.rounds):
            for name, losses in (("eager", loss), ("compiled", compiled)):
                started_cpu = time.process_time()
                runs[name].append(ms_per_call(lambda i: update(i, losses), n=50, warm=5))
                cpu[name].append((time.process_time() - started_cpu) / 55 * 1e3)
        wall = {name: statistics.median(v) for name, v in runs.items()}
        cpu_ms = {name: statistics.median(v) for name, v in cpu.items()}
        paired = statistics.median(c / e for c, e in zip(runs["compiled"], runs["eager"]))
        print(f"  update eager: {wall['eager']:.2f}, compiled: {wall['compiled']:.2f} wall "
              f"(medians of {args.rounds} alternating rounds of 50; compiled/eager {paired:.3f}, median of the "
              f"rounds' ratios); CPU time {cpu_ms['eager']:.2f} vs {cpu_ms['compiled']:.2f} "
              f"({cpu_ms['compiled'] / cpu_ms['eager']:.3f})")
        print(json.dumps({"ms_per_update_wall": wall, "ms_per_update_cpu": cpu_ms, "compiled_vs_eager_wall": paired,
                          "runs_wall": runs, "runs_cpu": cpu, "fallbacks": compiled.fallbacks}))
    if args.cprofile:
        profile = cProfile.Profile()
        profile.runcall(lambda: [update(i) for i in range(200)])
        pstats.Stats(profile).sort_stats("tottime").print_stats(20)


def bare_critic_timings(loss: TD3BCLoss, actor, critic, batch) -> dict:
    """Callables for: TorchRL's critic step, the same step on plain modules and tensors, one parameter swap."""
    target_actor, q1, q2, target_q1, target_q2 = (copy.deepcopy(m.module) for m in (actor, critic, critic, critic, critic))
    optim_bare = torch.optim.Adam([*q1.parameters(), *q2.parameters()], lr=1e-3, fused=True)
    optim_loss = torch.optim.Adam(loss.qvalue_network_params.values(True, True), lr=1e-3, fused=True)
    obs, goal, action = batch["observation"], batch["desired_goal"], batch["action"]
    next_obs, next_goal, reward = batch["next", "observation"], batch["next", "desired_goal"], batch["next", "reward"]
    not_done = 1 - batch["next", "terminated"].float()

    def torchrl_step(_i):
        optim_loss.zero_grad()
        loss.value_loss(batch)[0].backward()
        optim_loss.step()

    def bare_step(_i):
        with torch.no_grad():
            noise = (loss.policy_noise * torch.randn_like(action)).clamp(-loss.noise_clip, loss.noise_clip)
            next_action = (target_actor(next_obs, next_goal) + noise).clamp(-1, 1)
            next_q = torch.min(target_q1(next_obs, next_goal, next_action), target_q2(next_obs, next_goal, next_action))
            y = reward + loss.value_estimator.gamma * not_done * next_q
        value = (q1(obs, goal, action) - y).pow(2).mean() + (q2(obs, goal, action) - y).pow(2).mean()
        optim_bare.zero_grad()
        value.backward()
        optim_bare.step()

    def parameter_swap(_i):
        with loss.qvalue_network_params[0].to_module(critic, preserve_module_state=False):
            pass

    return {"critic step, TorchRL TD3Loss": torchrl_step, "critic step, bare (same modules)": bare_step,
            "index + to_module of one critic's parameters": parameter_swap}


if __name__ == "__main__":
    main()
