"""Speed of the RLBench-like robosuite tasks: env steps/s and reset time, per task.

    cd /work/main && PYTHONPATH=. python benchmarks/robosuite_env_speed.py [task ...] [--steps 300] [--resets 20]

For each task: build time, mean soft-reset time, and env steps/s of the plain gymnasium env (physics +
IK + observation, resets excluded) under (a) uniform random actions and (b) the task's rule-based
controller, plus the TorchRL env's rollout steps/s (random actions, resets included). One env step is
0.2 s of simulated time (100 physics substeps of 2 ms); a full command moves the grip site 0.05 m.
"""
from __future__ import annotations

import argparse
import time

import numpy as np


def bench_task(task: str, steps: int, resets: int, torchrl_steps: int):
    from torchrl_rlingua.controllers.rlbench import RLBENCH_CONTROLLERS
    from torchrl_rlingua.envs.robosuite_tasks import (RLBENCH_ACTION_LAYOUT, RLBENCH_OBSERVATION_LAYOUTS,
                                                      make_gym_env, make_rlbench_like_env)

    t0 = time.perf_counter()
    env = make_gym_env(task, seed=0)
    build = time.perf_counter() - t0
    env.reset(seed=0)
    t0 = time.perf_counter()
    for i in range(resets):
        env.reset(seed=i)
    reset_ms = (time.perf_counter() - t0) / resets * 1e3

    def timed(policy):
        rng = np.random.default_rng(0)
        obs, _ = env.reset(seed=123)
        spent, n = 0.0, 0
        while n < steps:
            action = policy(obs, rng)
            t = time.perf_counter()
            obs, _, term, trunc, _ = env.step(action)
            spent += time.perf_counter() - t
            n += 1
            if term or trunc:
                obs, _ = env.reset(seed=1000 + n)
        return n / spent

    random_sps = timed(lambda obs, rng: rng.uniform(-1, 1, 7))
    ctrl = RLBENCH_CONTROLLERS.get(task)
    layout = RLBENCH_OBSERVATION_LAYOUTS[task]
    ctrl_sps = float("nan")
    if ctrl is not None:
        ctrl_sps = timed(lambda obs, rng: RLBENCH_ACTION_LAYOUT.to_normalized(ctrl(**layout.extract_numpy(obs))))
    env.close()

    tenv = make_rlbench_like_env(task, seed=0)
    tenv.rollout(5, break_when_any_done=False)
    t0 = time.perf_counter()
    tenv.rollout(torchrl_steps, break_when_any_done=False)
    torchrl_sps = torchrl_steps / (time.perf_counter() - t0)
    tenv.close()
    return dict(task=task, build_s=build, reset_ms=reset_ms, random_sps=random_sps, controller_sps=ctrl_sps,
                torchrl_sps=torchrl_sps)


def main(argv=None):
    from torchrl_rlingua.envs.robosuite_tasks import RLBENCH_TASK_CLASSES

    parser = argparse.ArgumentParser()
    parser.add_argument("tasks", nargs="*")
    parser.add_argument("--steps", type=int, default=300)
    parser.add_argument("--resets", type=int, default=20)
    parser.add_argument("--torchrl-steps", type=int, default=200)
    args = parser.parse_args(argv)
    tasks = args.tasks or list(RLBENCH_TASK_CLASSES)
    print(f"{'task':38s} {'build s':>8s} {'reset ms':>9s} {'random st/s':>12s} {'ctrl st/s':>10s} {'torchrl st/s':>13s}")
    for task in tasks:
        r = bench_task(task, args.steps, args.resets, args.torchrl_steps)
        print(f"{r['task']:38s} {r['build_s']:8.2f} {r['reset_ms']:9.2f} {r['random_sps']:12.0f} "
              f"{r['controller_sps']:10.0f} {r['torchrl_sps']:13.0f}", flush=True)


if __name__ == "__main__":
    main()
