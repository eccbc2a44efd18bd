"""Diagnostic: how far do a PandaStack run's late training episodes get, object by object?

    python benchmarks/stack_progress.py --run benchmarks/results/PandaStack/stack-100k-label5/rlingua-s0

Reads ``<run>/checkpoint``'s R_RL buffer (the steps the policy acted on; late in training that is
nearly every step) and reports, over its last ``--last`` stored transitions, the fraction whose
next state has object 1 on its target, object 2 on its target, and both (panda-gym's success).
Distances use the stored, never relabelled goals; "on target" is per object, ``< --threshold`` m.
"""
from __future__ import annotations

import argparse
from pathlib import Path

from torchrl_rlingua.results.diagnostics import load_buffer, newest_transitions
from torchrl_rlingua.train import load_run


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--run", required=True, help="a PandaStack run folder (rlingua train's --out) with a checkpoint")
    p.add_argument("--last", type=int, default=10_000, help="how many of the newest transitions to read")
    p.add_argument("--threshold", type=float, default=0.05)
    args = p.parse_args(argv)

    run = Path(args.run)
    task = load_run(run).config.task
    if task != "PandaStack":
        raise ValueError(f"{run} is a {task} run; this diagnostic reads PandaStack's two-object goal")
    data = newest_transitions(load_buffer(run, "rl_buffer"), args.last)
    n = len(data)
    achieved, desired = data["next", "achieved_goal"], data["next", "desired_goal"]
    placed = [(achieved[:, i:i + 3] - desired[:, i:i + 3]).norm(dim=-1) < args.threshold for i in (0, 3)]
    both = placed[0] & placed[1]
    print(f"{args.run}: last {n} policy steps; next state has object 1 on target {placed[0].float().mean():.2f}, "
          f"object 2 {placed[1].float().mean():.2f}, both {both.float().mean():.2f}")


if __name__ == "__main__":
    main()
