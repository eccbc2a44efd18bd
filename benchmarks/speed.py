"""Training-loop speed, side by side in one run: this library vs stable-baselines3's TD3+HER.

    pip install -e ".[bench]"                  # stable-baselines3, an optional benchmark dependency
    python benchmarks/speed.py --steps 2000 --repeats 3
    python benchmarks/speed.py --variant fp32= --variant "bf16=--precision bf16" --floor
    python benchmarks/speed.py --variant eager= --variant "compiled=--compile" --floor

Both train PandaReach with one gradient update per env step, batch 256, [400, 300] MLPs, HER
"future" 0.8, learning starts at 100 steps; runs alternate (each ``--variant`` of ours, SB3, ...)
in fresh processes and the medians are reported. ``--floor`` also times a bare hand-written
PyTorch TD3 update with the same networks and batch (no env, no replay buffer, no TensorDict):
the compute floor a training loop cannot go below on this CPU. ``--collector`` also times collection alone: a stock
``torchrl.collectors.Collector`` with the exploration policy (bare, and writing each batch to a replay
buffer) vs ``LLMMixedCollector`` (p = 0.25, routing into two HER buffers), and raw gymnasium stepping,
taking turns batch by batch within one process, in wall-clock and in process-CPU time
(``python benchmarks/speed.py --child collection --steps 1000 --rounds 12`` runs it alone).
A ``--compile`` variant's rate includes compiling; ``<name>_excluding_compile_steps_per_s`` leaves
that time out. The load average (``os.getloadavg``) before and after is recorded: on a shared
machine, compare ratios from one invocation, not rates across invocations.
"""
from __future__ import annotations

import argparse
import functools
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

import gymnasium as gym

ROOT = Path(__file__).resolve().parents[1]


def this_checkout_first() -> dict:
    """The environment of child processes: this checkout's ``torchrl_rlingua`` before any installed copy."""
    import os

    paths = [str(ROOT), *filter(None, [os.environ.get("PYTHONPATH")])]
    return {**os.environ, "PYTHONPATH": os.pathsep.join(paths)}


def ours(steps: int, extra: list[str]) -> dict:
    from importlib.util import module_from_spec, spec_from_file_location
    import tempfile

    spec = spec_from_file_location("train_rlingua", ROOT / "examples" / "train_rlingua.py")
    train = module_from_spec(spec)
    spec.loader.exec_module(train)
    with tempfile.TemporaryDirectory() as out:
        # The script's own rate covers its training loop (from the first env step to the last
        # update), like SB3's ``learn``; setup, the final checkpoint and the plot are left out.
        summary = train.main(["--total-steps", str(steps), "--eval-interval", str(10 * steps), "--eval-episodes",
                              "1", "--checkpoint-interval", str(10 * steps), "--out", out, "--no-progress", *extra])
        # With --compile, the loop's time includes compiling (the first updates): also reported apart.
        return {"steps_per_s": summary["steps_per_second"], "compile_s": summary.get("compile_seconds", 0.0)}


def sb3(steps: int, extra: list[str]) -> float:
    """SB3's TD3+HER; ``extra`` = ``[threads]``: torch threads (ours train with ``--threads 1`` unless told)."""
    import numpy as np
    import panda_gym  # noqa: F401
    import torch
    from stable_baselines3 import TD3, HerReplayBuffer
    from stable_baselines3.common.noise import NormalActionNoise

    if extra:
        torch.set_num_threads(int(extra[0]))

    env = gym.make("PandaReach-v3")
    model = TD3("MultiInputPolicy", env, replay_buffer_class=HerReplayBuffer,
                replay_buffer_kwargs=dict(n_sampled_goal=4, goal_selection_strategy="future"),
                learning_starts=100, batch_size=256, gamma=0.975, policy_kwargs=dict(net_arch=[400, 300]),
                action_noise=NormalActionNoise(np.zeros(3), 0.1 * np.ones(3)), verbose=0, seed=0)
    started = time.perf_counter()
    model.learn(steps)
    return steps / (time.perf_counter() - started)


def floor(steps: int, extra: list[str]) -> dict:
    """ms per bare TD3 update (critic step every update, actor + target step every 2nd), fp32 and bf16."""
    import copy

    import torch
    from torch import nn

    batch, obs_dim, act_dim = 256, 9, 3  # PandaReach: observation 6 + goal 3, action 3

    def mlp(i: int, o: int) -> nn.Module:
        return nn.Sequential(nn.Linear(i, 400), nn.ReLU(), nn.Linear(400, 300), nn.ReLU(), nn.Linear(300, o))

    def time_updates(bf16: bool) -> float:
        actor, q1, q2 = mlp(obs_dim, act_dim), mlp(obs_dim + act_dim, 1), mlp(obs_dim + act_dim, 1)
        targets = [copy.deepcopy(m) for m in (actor, q1, q2)]
        opt_actor = torch.optim.Adam(actor.parameters(), 1e-3, fused=True)
        opt_critic = torch.optim.Adam([*q1.parameters(), *q2.parameters()], 1e-3, fused=True)
        obs, next_obs = torch.randn(batch, obs_dim), torch.randn(batch, obs_dim)
        act, reward = torch.rand(batch, act_dim) * 2 - 1, -torch.rand(batch, 1)
        autocast = lambda: torch.autocast("cpu", dtype=torch.bfloat16, enabled=bf16)  # noqa: E731

        def update(i: int) -> None:
            with torch.no_grad(), autocast():
                noise = (0.2 * torch.randn(batch, act_dim)).clamp(-0.5, 0.5)
                next_act = (torch.tanh(targets[0](next_obs)) + noise).clamp(-1, 1)
                x = torch.cat([next_obs, next_act], -1)
                y = reward + 0.975 * torch.min(targets[1](x), targets[2](x)).float()
            with autocast():
                x = torch.cat([obs, act], -1)
                loss = (q1(x).float() - y).pow(2).mean() + (q2(x).float() - y).pow(2).mean()
            opt_critic.zero_grad()
            loss.backward()
            opt_critic.step()
            if i % 2 == 0:
                with autocast():
                    loss = -q1(torch.cat([obs, torch.tanh(actor(obs))], -1)).float().mean()
                opt_actor.zero_grad()
                loss.backward()
                opt_actor.step()
                with torch.no_grad():
                    for net, target in zip((actor, q1, q2), targets):
                        torch._foreach_lerp_(list(target.parameters()), list(net.parameters()), 0.005)

        for i in range(20):
            update(i)
        started = time.perf_counter()
        for i in range(steps):
            update(i)
        return (time.perf_counter() - started) / steps * 1e3

    return {"fp32_ms_per_update": time_updates(False), "bf16_ms_per_update": time_updates(True),
            "threads": torch.get_num_threads()}


def collection(steps: int, extra: list[str], rounds: int = 3, episodes: str = "fixed", p: float = 0.25) -> dict:
    """Collection alone: raw gymnasium, a stock Collector (bare, and writing each batch to a replay buffer
    as any training does) and LLMMixedCollector (routing into two HER buffers), interleaved
    batch by batch in one process; rates in wall-clock and process-CPU time. ``p``: the controller's
    probability per step (0.25: the paper's start; 0: the collector's fixed cost alone, the controller
    never asked).

    Each of the four collects ``rounds`` x ``steps`` env steps in batches of 50, and they take turns
    after every batch, so the host's drift (±10 % from minute to minute on a shared machine) hits all
    four alike: the overhead is the median over batches of each batch's cost ratio, reported with its
    quartiles. The first batch of each (start-up) is left out. The CPU-time figures
    (``time.process_time``: this process's own compute) are the ones to compare on a shared machine.

    ``episodes="fixed"``: success does not end an episode (every episode runs panda-gym's 50 steps, as
    Fetch's do), so every collector resets the env equally often and the comparison is the collectors'
    own cost. ``"natural"``: PandaReach as it is, where an episode ends on success; the mixed collector's
    controller then solves and ends ~4x more episodes than the untrained policy alone, and each extra
    env reset is counted against it. The number of episodes of each is reported.
    """

    import panda_gym  # noqa: F401
    import torch
    from torchrl.collectors import Collector
    from torchrl.data import LazyTensorStorage, TensorDictReplayBuffer

    from torchrl_rlingua.collectors import DecayingBernoulliSelector, LLMMixedCollector
    from torchrl_rlingua.controllers import ControllerModule, load_task_controller
    from torchrl_rlingua.data import GoalRelabel, GoalStore
    from torchrl_rlingua.envs import make_panda_env
    from torchrl_rlingua.envs.builder import build_env
    from torchrl_rlingua.models import make_exploration_policy, make_td3_actor_critic
    from torchrl_rlingua.tasks import get_task

    torch.set_num_threads(1)
    task, batch = "PandaReach", 50
    if episodes == "fixed":
        make = functools.partial(build_env, _never_terminating(get_task(task)))
    elif episodes == "natural":
        make = functools.partial(make_panda_env, task)
    else:
        raise ValueError(f"episodes must be 'fixed' or 'natural', got {episodes!r}")
    env = make(seed=0)
    actor, _ = make_td3_actor_critic(env)
    policy = make_exploration_policy(actor, env.action_spec)
    controller = ControllerModule(load_task_controller(task), env.observation_layout, env.action_layout)
    frames = (rounds * steps // batch + 1) * batch  # + the start-up batch

    def raw_batches():
        gym_env = gym.make(f"{task}-v3")
        if episodes == "fixed":
            gym_env = _NeverTerminates(gym_env)
        gym_env.reset(seed=0)
        while True:
            ends = 0
            for _ in range(batch):
                _, _, term, trunc, _ = gym_env.step(gym_env.action_space.sample())
                if term or trunc:
                    gym_env.reset()
                    ends += 1
            yield ends

    def collected(collector, buffer=None):
        for data in collector:
            if buffer is not None:
                buffer.extend(data.reshape(-1))
            yield int(data.get(("next", "done")).sum())
        collector.shutdown()

    store = GoalStore(2 * frames, 3)
    relabel = GoalRelabel(store, env.goal_reward_fn, env.goal_success_fn)
    two_buffers = [TensorDictReplayBuffer(storage=LazyTensorStorage(frames), transform=relabel) for _ in range(2)]
    runs = {
        "raw_gym": raw_batches(),
        "stock_collector": collected(Collector(make, policy, frames_per_batch=batch, total_frames=frames)),
        "stock_collector_with_buffer": collected(Collector(make, policy, frames_per_batch=batch, total_frames=frames),
                                                 TensorDictReplayBuffer(storage=LazyTensorStorage(frames))),
        "mixed_collector": collected(LLMMixedCollector(
            make, policy, controller, DecayingBernoulliSelector(p, 1.0), frames_per_batch=batch,
            total_frames=frames, llm_buffer=two_buffers[0], rl_buffer=two_buffers[1], goal_store=store)),
    }
    wall = {name: [] for name in runs}
    cpu = {name: [] for name in runs}
    ended = dict.fromkeys(runs, 0)
    for i in range(frames // batch):
        for name, batches in runs.items():
            w, c = time.perf_counter(), time.process_time()
            n = next(batches)
            w, c = time.perf_counter() - w, time.process_time() - c
            if i:  # the first batch is start-up
                wall[name].append(w)
                cpu[name].append(c)
                ended[name] += n
    for batches in runs.values():
        batches.close()
    out = {f"{k}_steps_per_s": batch * len(v) / sum(v) for k, v in wall.items()}
    out.update({f"{k}_cpu_steps_per_s": batch * len(v) / sum(v) for k, v in cpu.items()})
    for clock, times in (("", wall), ("cpu_", cpu)):
        for base in ("stock_collector", "stock_collector_with_buffer"):
            name = base.removeprefix("stock_collector").strip("_") or "stock"
            out[f"mixed_{clock}overhead_vs_{name}"] = sum(times["mixed_collector"]) / sum(times[base]) - 1
            per_batch = [m / b - 1 for b, m in zip(times[base], times["mixed_collector"])]
            out[f"mixed_{clock}overhead_vs_{name}_paired_median"] = statistics.median(per_batch)
            out[f"mixed_{clock}overhead_vs_{name}_paired_quartiles"] = (
                statistics.quantiles(per_batch, n=4)[::2] if len(per_batch) > 1 else per_batch * 2)
    out["batches"] = len(cpu["mixed_collector"])
    out["frames_per_batch"] = batch
    out["episodes"] = episodes
    out["p"] = p
    out["episodes_ended"] = ended
    out["cpu"] = cpu_description()
    return out


class _NeverTerminates(gym.Wrapper):
    """A gymnasium env whose episodes end only at the time limit (``terminated`` always False)."""

    def step(self, action):
        obs, reward, _, truncated, info = self.env.step(action)
        return obs, reward, False, truncated, info


def _never_terminating(spec):
    """``spec`` with episodes that end only at the time limit (see :class:`_NeverTerminates`)."""
    import dataclasses

    def make_gym_env(seed=None, **kwargs):
        return _NeverTerminates(spec.gym_env(seed=seed, **kwargs))

    return dataclasses.replace(spec, make_gym_env=make_gym_env, terminates_on_success=False)


def cpu_description() -> dict:
    """What the figures were measured on: the hosts behind this machine change (AMX Xeon, AVX2 EPYC)."""
    import platform

    import torch

    from torchrl_rlingua.models import cpu_has_native_bf16

    info = Path("/proc/cpuinfo")
    lines = info.read_text().splitlines() if info.exists() else []
    model = next((line.split(":", 1)[1].strip() for line in lines if line.startswith("model name")),
                 platform.processor())
    return {"model": model, "capability": torch.backends.cpu.get_cpu_capability(),
            "native_bf16": cpu_has_native_bf16(), "threads": torch.get_num_threads()}


def in_subprocess(which: str, steps: int, extra: list[str], rounds: int = 3, episodes: str = "fixed",
                  p: float = 0.25):
    cmd = [sys.executable, __file__, "--child", which, "--steps", str(steps), "--rounds", str(rounds),
           "--episodes", episodes, "--p", str(p), "--", *extra]
    proc = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT, env=this_checkout_first())
    if proc.returncode != 0:
        raise RuntimeError(f"{which} failed:\n{proc.stderr[-3000:]}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--steps", type=int, default=2000)
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--variant", action="append", default=None, metavar="NAME=ARGS",
                   help="a configuration of ours: name, '=', train_rlingua.py arguments (repeatable; "
                        "default: one variant 'ours' with the arguments after '--')")
    p.add_argument("--floor", action="store_true", help="also time a bare PyTorch TD3 update (compute floor)")
    p.add_argument("--collector", action="store_true", help="also time collection alone")
    p.add_argument("--rounds", type=int, default=3,
                   help="collection alone: each collector runs --rounds x --steps env steps, the four taking turns "
                        "batch by batch (paired medians over batches)")
    p.add_argument("--episodes", choices=("fixed", "natural"), default="fixed",
                   help="collection alone: 'fixed' (default): success does not end an episode, so every collector "
                        "resets as often; 'natural': PandaReach as it is, where the mixed collector's controller "
                        "ends more episodes early and pays for the extra resets")
    p.add_argument("--p", type=float, default=0.25,
                   help="collection alone: the mixed collector's probability of the controller per step (0.25, "
                        "the paper's start; 0: its fixed cost alone)")
    p.add_argument("--sb3-threads", type=int, nargs="+", default=[1], metavar="N",
                   help="torch threads of SB3's runs, one SB3 entry per value (default 1, as ours: rlingua train "
                        "--threads 1); the first is 'sb3', the others 'sb3_threadsN'")
    p.add_argument("--child", default=None, help=argparse.SUPPRESS)
    p.add_argument("extra", nargs=argparse.REMAINDER, help="after '--': more train_rlingua.py arguments for ours")
    args = p.parse_args(argv)
    extra = [a for a in args.extra if a != "--"]
    if args.child:
        child = {"ours": ours, "sb3": sb3,
                 "collection": functools.partial(collection, rounds=args.rounds, episodes=args.episodes, p=args.p),
                 "floor": floor}[args.child]
        print(json.dumps(child(args.steps, extra)))
        return
    variants = dict(v.split("=", 1) for v in args.variant) if args.variant else {"ours": " ".join(extra)}
    sb3_runs = {("sb3" if i == 0 else f"sb3_threads{n}"): [str(n)] for i, n in enumerate(args.sb3_threads)}
    results = {name: [] for name in [*variants, *sb3_runs]}
    compile_s = {name: [] for name in variants}
    load_before = os.getloadavg()
    for _ in range(args.repeats):
        for name in results:
            which, run_args = ("sb3", sb3_runs[name]) if name in sb3_runs else ("ours", variants[name].split())
            out = in_subprocess(which, args.steps, run_args)
            rate = out["steps_per_s"] if isinstance(out, dict) else out
            results[name].append(rate)
            if isinstance(out, dict):
                compile_s[name].append(out["compile_s"])
            print(f"{name}: {rate:.1f} steps/s", flush=True)
    report = {f"{name}_steps_per_s": statistics.median(v) for name, v in results.items()}
    report["sb3_threads"] = args.sb3_threads
    for name in variants:
        for base in sb3_runs:
            report[f"{name}_vs_{base}"] = report[f"{name}_steps_per_s"] / report[f"{base}_steps_per_s"]
        if any(compile_s[name]):
            rates = [args.steps / (args.steps / r - c) for r, c in zip(results[name], compile_s[name])]
            report[f"{name}_compile_s"] = statistics.median(compile_s[name])
            report[f"{name}_excluding_compile_steps_per_s"] = statistics.median(rates)
            report[f"{name}_excluding_compile_vs_sb3"] = statistics.median(rates) / report["sb3_steps_per_s"]
    report["load_average_1_5_15min"] = {"before": load_before, "after": os.getloadavg()}
    report["runs"] = results
    report["cpu"] = cpu_description()
    if args.floor:
        report["floor"] = in_subprocess("floor", 300, [])
    if args.collector:
        report["collection"] = in_subprocess("collection", args.steps, [], rounds=args.rounds, episodes=args.episodes,
                                             p=args.p)
    print(json.dumps(report, indent=2))


if __name__ == "__main__":
    main()
