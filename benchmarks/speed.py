"""Training-loop speed, side by side in one run: this library vs stable-baselines3's TD3+HER.

    pip install "stable-baselines3==2.9.*"     # optional benchmark dependency
    python benchmarks/speed.py --steps 2000 --repeats 3

Both train PandaReach with one gradient update per env step, batch 256, [400, 300] MLPs, HER
"future" 0.8, learning starts at 100 steps; runs alternate (ours, SB3, ours, ...) in fresh
processes and the medians are reported. ``--collector`` also times collection alone: a stock
``torchrl.collectors.Collector`` with the exploration policy vs ``LLMMixedCollector`` (p = 0.25,
routing into two HER buffers), and raw gymnasium stepping, alternating within one process.
"""
from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def ours(steps: int, extra: list[str]) -> float:
    from importlib.util import module_from_spec, spec_from_file_location
    import tempfile

    spec = spec_from_file_location("train_rlingua", ROOT / "examples" / "train_rlingua.py")
    train = module_from_spec(spec)
    spec.loader.exec_module(train)
    with tempfile.TemporaryDirectory() as out:
        started = time.perf_counter()
        train.main(["--total-steps", str(steps), "--eval-interval", str(10 * steps), "--eval-episodes", "1",
                    "--checkpoint-interval", str(10 * steps), "--out", out, "--no-progress", *extra])
        return steps / (time.perf_counter() - started)


def sb3(steps: int, extra: list[str]) -> float:
    import gymnasium as gym
    import numpy as np
    import panda_gym  # noqa: F401
    from stable_baselines3 import TD3, HerReplayBuffer
    from stable_baselines3.common.noise import NormalActionNoise

    env = gym.make("PandaReach-v3")
    model = TD3("MultiInputPolicy", env, replay_buffer_class=HerReplayBuffer,
                replay_buffer_kwargs=dict(n_sampled_goal=4, goal_selection_strategy="future"),
                learning_starts=100, batch_size=256, gamma=0.975, policy_kwargs=dict(net_arch=[400, 300]),
                action_noise=NormalActionNoise(np.zeros(3), 0.1 * np.ones(3)), verbose=0, seed=0)
    started = time.perf_counter()
    model.learn(steps)
    return steps / (time.perf_counter() - started)


def collection(steps: int, extra: list[str], rounds: int = 3) -> dict:
    """Collection alone, alternating raw gymnasium / stock Collector / LLMMixedCollector ``rounds`` times."""
    import functools

    import gymnasium as gym
    import panda_gym  # noqa: F401
    import torch
    from torchrl.collectors import Collector
    from torchrl.data import LazyTensorStorage, TensorDictReplayBuffer

    from torchrl_rlingua.collectors import DecayingBernoulliSelector, LLMMixedCollector
    from torchrl_rlingua.controllers import ControllerModule
    from torchrl_rlingua.data import GoalRelabel, GoalStore
    from torchrl_rlingua.envs import load_task_controller, make_panda_env
    from torchrl_rlingua.models import make_exploration_policy, make_td3_actor_critic

    torch.set_num_threads(1)
    task = "PandaReach"
    make = functools.partial(make_panda_env, task)
    env = make(seed=0)
    actor, _ = make_td3_actor_critic(env)
    policy = make_exploration_policy(actor, env.action_spec)
    controller = ControllerModule(load_task_controller(task), env.observation_layout, env.action_layout)

    def raw() -> float:
        gym_env = gym.make(f"{task}-v3")
        gym_env.reset(seed=0)
        started = time.perf_counter()
        for _ in range(steps):
            _, _, term, trunc, _ = gym_env.step(gym_env.action_space.sample())
            if term or trunc:
                gym_env.reset()
        return steps / (time.perf_counter() - started)

    def timed(collector) -> float:
        started = time.perf_counter()
        for _ in collector:
            pass
        rate = steps / (time.perf_counter() - started)
        collector.shutdown()
        return rate

    def stock() -> float:
        return timed(Collector(make, policy, frames_per_batch=50, total_frames=steps))

    def mixed() -> float:
        store = GoalStore(2 * steps, 3)
        relabel = GoalRelabel(store, env.goal_reward_fn, env.goal_success_fn)
        buffers = [TensorDictReplayBuffer(storage=LazyTensorStorage(steps), transform=relabel) for _ in range(2)]
        return timed(LLMMixedCollector(make, policy, controller, DecayingBernoulliSelector(0.25, 1.0),
                                       frames_per_batch=50, total_frames=steps, llm_buffer=buffers[0],
                                       rl_buffer=buffers[1], goal_store=store))

    rates = {"raw_gym": [], "stock_collector": [], "mixed_collector": []}
    for _ in range(rounds):
        for name, fn in (("raw_gym", raw), ("stock_collector", stock), ("mixed_collector", mixed)):
            rates[name].append(fn())
    out = {f"{k}_steps_per_s": statistics.median(v) for k, v in rates.items()}
    out["mixed_overhead_vs_stock"] = out["stock_collector_steps_per_s"] / out["mixed_collector_steps_per_s"] - 1
    out["runs"] = rates
    return out


def in_subprocess(which: str, steps: int, extra: list[str]):
    cmd = [sys.executable, __file__, "--child", which, "--steps", str(steps), "--", *extra]
    proc = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT)
    if proc.returncode != 0:
        raise RuntimeError(f"{which} failed:\n{proc.stderr[-3000:]}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--steps", type=int, default=2000)
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--collector", action="store_true", help="also time collection alone")
    p.add_argument("--child", default=None, help=argparse.SUPPRESS)
    p.add_argument("extra", nargs=argparse.REMAINDER, help="after '--': more train_rlingua.py arguments for ours")
    args = p.parse_args(argv)
    extra = [a for a in args.extra if a != "--"]
    if args.child:
        print(json.dumps({"ours": ours, "sb3": sb3, "collection": collection}[args.child](args.steps, extra)))
        return
    results = {"ours": [], "sb3": []}
    for _ in range(args.repeats):
        for which in ("ours", "sb3"):
            results[which].append(in_subprocess(which, args.steps, extra))
            print(f"{which}: {results[which][-1]:.1f} steps/s", flush=True)
    report = {k: statistics.median(v) for k, v in results.items()}
    report["speedup"] = report["ours"] / report["sb3"]
    report["runs"] = results
    if args.collector:
        report["collection"] = in_subprocess("collection", args.steps, [])
    print(json.dumps(report, indent=2))


if __name__ == "__main__":
    main()
