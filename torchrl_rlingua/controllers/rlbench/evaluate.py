"""Measure a controller (or the random policy) on an RLBench-like task.

    PYTHONPATH=. python -m torchrl_rlingua.controllers.rlbench.evaluate push_button --episodes 50
    PYTHONPATH=. python -m torchrl_rlingua.controllers.rlbench.evaluate push_button --random --episodes 50

Episode ``i`` is reset with seed ``seed + i``; the random policy draws uniform actions in [-1, 1]^7
from ``numpy.random.default_rng(seed + 10_000 + i)``.
"""
from __future__ import annotations

import argparse
import time

import numpy as np


def run_episodes(task: str, controller=None, episodes: int = 50, seed: int = 0, env=None, verbose=False):
    """Returns ``(successes, lengths)`` lists; ``controller=None`` runs the random policy."""
    from torchrl_rlingua.envs.robosuite_tasks import RLBENCH_ACTION_LAYOUT, RLBENCH_OBSERVATION_LAYOUTS, make_gym_env

    env = env or make_gym_env(task)
    layout = RLBENCH_OBSERVATION_LAYOUTS[task]
    successes, lengths = [], []
    for i in range(episodes):
        obs, info = env.reset(seed=seed + i)
        rng = np.random.default_rng(seed + 10_000 + i)
        done, t, success = False, 0, False
        while not done:
            if controller is None:
                action = rng.uniform(-1.0, 1.0, 7)
            else:
                physical = controller(**layout.extract_numpy(obs))
                action = RLBENCH_ACTION_LAYOUT.to_normalized(np.asarray(physical, dtype=np.float64))
            obs, reward, terminated, truncated, info = env.step(action)
            success = bool(info["success"][0])
            done = terminated or truncated
            t += 1
        successes.append(success)
        lengths.append(t)
        if verbose:
            print(f"episode {i}: success={success} steps={t}", flush=True)
    return successes, lengths


def main(argv=None):
    parser = argparse.ArgumentParser()
    parser.add_argument("task")
    parser.add_argument("--episodes", type=int, default=50)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--random", action="store_true")
    parser.add_argument("-v", "--verbose", action="store_true")
    args = parser.parse_args(argv)
    from torchrl_rlingua.controllers.rlbench import RLBENCH_CONTROLLERS

    controller = None if args.random else RLBENCH_CONTROLLERS[args.task]
    t0 = time.time()
    succ, lens = run_episodes(args.task, controller, args.episodes, args.seed, verbose=args.verbose)
    name = "random" if args.random else "controller"
    ok = [l for s, l in zip(succ, lens) if s]
    print(f"{args.task} {name}: {sum(succ)}/{len(succ)} successes ({100 * np.mean(succ):.0f}%), "
          f"mean steps of successes {np.mean(ok) if ok else float('nan'):.1f}, {time.time() - t0:.1f} s")


if __name__ == "__main__":
    main()
