"""Run an experiment (``benchmarks/experiments/<name>.toml``): every declared run, resumable.

    python benchmarks/sweep.py push-40k-label5                         # all its tasks, methods and seeds
    python benchmarks/sweep.py push-40k-label5 --seeds 2 --jobs 1      # part of it
    python benchmarks/sweep.py stack-500k-warm50k-ep50-im50-actor512 --stop-after 100000   # 100 000 steps more now
    python benchmarks/sweep.py rlbench-50k-label5-avg-actor512 --stop-at 30000   # each run to 30 000 steps in all
    python benchmarks/sweep.py rlbench-50k-label5-avg-actor512 --heldout 200   # then 200 held-out episodes each

Each training run goes through ``python -m torchrl_rlingua train`` (one torch thread, at most ``--jobs``
at once) into ``benchmarks/results/<task>/<experiment>/<method>-s<seed>/``; the trainer records its
command there (``command.txt``, relative to the repository, one line per invocation). A finished run
(``summary.json``) is skipped, an unfinished one resumed from its checkpoint with ``--resume``. The
controller alone (method ``controller``) is evaluated on the run's first eval episodes. Then
``rlingua report``. See benchmarks/README.md.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main(argv=None) -> int:
    from torchrl_rlingua.results.experiments import METHODS, ExperimentError, find_experiment
    from torchrl_rlingua.results.runs import experiments_dir, results_dir
    from torchrl_rlingua.results.sweep import run_sweep

    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("experiment", help="an experiment name (benchmarks/experiments/<name>.toml) or its file")
    p.add_argument("--tasks", nargs="+", help="only these of its tasks")
    p.add_argument("--seeds", nargs="+", type=int, help="only these of its seeds")
    p.add_argument("--methods", nargs="+", choices=METHODS, help="only these of its methods")
    p.add_argument("--jobs", type=int, default=2, help="runs at once (1 torch thread each; default 2)")
    p.add_argument("--stop-after", type=int, default=None, metavar="N",
                   help="stop each run after N env steps of this invocation (the next sweep resumes it)")
    p.add_argument("--stop-at", type=int, default=None, metavar="N",
                   help="stop each run once it has N env steps in all, counting earlier invocations (resumable)")
    p.add_argument("--heldout", type=int, default=0, metavar="N",
                   help="then evaluate each training run's last checkpoint on N held-out episodes (heldout.json)")
    p.add_argument("--results", default=None, help="results folder (default benchmarks/results)")
    args = p.parse_args(argv)
    try:
        exp = find_experiment(args.experiment, experiments_dir(ROOT), ROOT)
        run_sweep(exp, ROOT, Path(args.results) if args.results else results_dir(ROOT), tasks=args.tasks,
                  seeds=args.seeds, methods=args.methods, jobs=args.jobs, stop_after=args.stop_after,
                  stop_at=args.stop_at, heldout=args.heldout, log=lambda m: print(m, flush=True))
    except ExperimentError as err:
        print(f"sweep.py: error: {err}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
