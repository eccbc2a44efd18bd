"""Figures and a markdown table from a sweep's results (see ``benchmarks/sweep.py``).

    python benchmarks/report.py [--results benchmarks/results]

Per task: ``<task>.png`` in the paper's style (success vs env steps; mean over seeds after an
exponential moving average with smoothing 0.95, min–max band across seeds, the controller alone as
a horizontal line; the unsmoothed mean dotted, since EMA lags on short curves) and rows of
``results.md``: env steps to 0.8 and to 0.9 eval success (or ``--thresholds``; median and range
over seeds; ">B" where a seed never got there within its budget B), final success, the mean of the
last five evals (whether a level is held, not just touched: one 50-episode eval has a
std of ~0.06 at 0.7 success), the best eval, and the ratio of RLingua's median steps to TD3's.
With ``--windows 42500-60000 82500-200000``, a second table gives each seed's mean eval over each
window of env steps (inclusive), seeds in order: whether a level is held over a stretch, per seed.
``--include-stopped`` also reports runs stopped by ``--stop-after`` (no ``summary.json``), from the
evals in their ``progress.json`` up to their last checkpoint; their label ends in "(stopped)".
"""
from __future__ import annotations

import argparse
import csv
import json
import statistics
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
HELD_EVALS = 5  # evals averaged for the "held" column
LIVE_ACTOR = " (live actor)"  # method suffix for the live actor's evals of --eval-average runs
STOPPED = " (stopped)"  # label suffix of runs stopped by --stop-after
LABELS = {"rlingua": "RLingua (TD3 + controller)", "td3": "TD3 (--no-controller; +HER on goal tasks)", "controller": "controller alone",
          "rlingua+critic_ctrl": "RLingua, critic also on R_LLM (ablation)",
          "rlingua-qfilter": "RLingua + Q-filter on the imitation term (ablation)",
          "rlingua-bf16": "RLingua, --precision bf16", "rlingua-utd0.5": "RLingua, --utd 0.5",
          "rlingua-bf16-utd0.5": "RLingua, --precision bf16 --utd 0.5", "rlingua-batch128": "RLingua, --batch-size 128",
          "rlingua-utd0.5-batch128": "RLingua, --utd 0.5 --batch-size 128",
          "rlingua-im5": "RLingua, --lambda-im 5 (ablation)", "rlingua-pmin0.1": "RLingua, --p-min 0.1 (ablation)",
          "rlingua-pmin0.1-utd2": "RLingua, --p-min 0.1 --utd 2 (ablation)",
          "rlingua+critic_ctrl-pmin0.1": "RLingua, --p-min 0.1, critic also on R_LLM (ablation)",
          "rlingua-label1": "RLingua + controller labels on policy steps, --lambda-label 1 (ablation)",
          "rlingua-label5": "RLingua + controller labels on policy steps, --lambda-label 5 (ablation)",
          "rlingua-label5-norm": "RLingua + labels (--lambda-label 5) + --obs-norm (ablation)",
          "rlingua-label5-avg": "RLingua + labels (--lambda-label 5), averaged actor (--eval-average 0.001)",
          "rlingua-label5-avg" + LIVE_ACTOR: "RLingua + labels (--lambda-label 5), live actor of the same runs",
          "rlingua-label5-avg-actor512": "RLingua + labels (--lambda-label 5), 512×3 actor, averaged actor",
          "rlingua-label5-avg-actor512" + LIVE_ACTOR: "RLingua + labels (--lambda-label 5), 512×3 actor, live actor",
          "rlingua-ep50-im5-actor512": "RLingua, whole controller episodes (--mix-episodes, p 0.5), λ_IM 5, 512×3 actor",
          "rlingua-ep50-im5-critic-actor512": "the same, critic also on R_LLM",
          "rlingua-step50-im5-actor512": "RLingua, per-step mixing at p 0.5, λ_IM 5, 512×3 actor",
          "rlingua-warm50k-ep50-im5-actor512": "50 000 controller-only steps (--warmup-steps), then whole episodes at p 0.5",
          "rlingua-warm50k-ep50-im50-actor512": "the same warm-up and mixing, λ_IM 50"}


def label(method: str) -> str:
    """The table and legend text of a method key (with its live-actor and stopped suffixes)."""
    stopped = STOPPED in method
    key = method.replace(STOPPED, "")
    base = key.removesuffix(LIVE_ACTOR)
    text = LABELS.get(key) or LABELS.get(base, base) + key[len(base):]
    return text + (STOPPED if stopped else "")


def eval_rows(run: Path) -> list[dict]:
    """A run's evals: ``eval.csv`` of a finished run, else the ``progress.json`` of its last checkpoint."""
    if (run / "eval.csv").exists():
        with open(run / "eval.csv") as f:
            return list(csv.DictReader(f))
    return json.loads((run / "progress.json").read_text())["evals"]


def curve_of(rows: list[dict], column: str = "success") -> tuple[list[int], list[float]]:
    return [int(r["step"]) for r in rows], [float(r[column]) for r in rows]


def ema(values: list[float], smoothing: float = 0.95) -> list[float]:
    """TensorBoard-style debiased exponential moving average."""
    out, last, weight = [], 0.0, 0.0
    for v in values:
        last = smoothing * last + (1 - smoothing) * v
        weight = smoothing * weight + (1 - smoothing)
        out.append(last / weight)
    return out


def steps_to(steps: list[int], success: list[float], threshold: float) -> int | None:
    return next((s for s, v in zip(steps, success) if v >= threshold), None)


def reported_runs(results: Path, task: str | None = None, include_stopped: bool = False) -> list[Path]:
    """Finished runs (a ``summary.json``), and with ``include_stopped`` runs with a checkpointed eval."""
    def wanted(run: Path) -> bool:
        return (run / "summary.json").exists() or (include_stopped and (run / "progress.json").exists()
                                                    and bool(eval_rows(run)))
    return [r for r in sorted(results.glob(f"{task or '*'}/*")) if wanted(r)]


def collect(task_runs: list[Path]) -> dict[str, dict[int, tuple[list[int], list[float]]]]:
    runs: dict[str, dict] = {}
    for run in task_runs:
        method, seed = run.name.rsplit("-s", 1)
        if not (run / "summary.json").exists():
            method += STOPPED
        if int(seed) in runs.get(method, {}):
            raise ValueError(f"{run}: {method} seed {seed} is in more than one results folder")
        rows = eval_rows(run)
        runs.setdefault(method, {})[int(seed)] = curve_of(rows)
        if "success_online" in rows[0]:  # --eval-average: the averaged actor's row, then the live one's
            runs.setdefault(method + LIVE_ACTOR, {})[int(seed)] = curve_of(rows, "success_online")
    return runs


def fmt_steps(values: list[int | None], budgets: list[int]) -> tuple[str, float | None]:
    """"median [min, max]" over seeds; ">budget" when no seed got there (">lo–hi" if their budgets differ)."""
    reached = [v for v in values if v is not None]
    if not reached:
        low, high = min(budgets), max(budgets)
        return (f">{high}" if low == high else f">{low}–{high}"), None
    if len(reached) < len(values):
        return f"{len(reached)}/{len(values)} seeds: median of those {statistics.median(reached):.0f}", None
    med = statistics.median(reached)
    return f"{med:.0f} [{min(reached)}, {max(reached)}]", med


def plot_task(task: str, runs: dict, out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5.5, 3.8 + 0.17 * len(runs)))  # room for the legend below the axes
    for method, seeds in runs.items():
        if method.startswith("controller"):
            mean = statistics.mean(curve[1][0] for curve in seeds.values())
            ax.axhline(mean, color="k", linestyle="--", label=f"{label(method)} ({mean:.2f})")
            continue
        length = min(len(s) for s, _ in seeds.values())
        steps = list(seeds.values())[0][0][:length]
        smoothed = [ema(v[:length]) for _, v in seeds.values()]
        mean = [statistics.mean(col) for col in zip(*smoothed)]
        low = [min(col) for col in zip(*smoothed)]
        high = [max(col) for col in zip(*smoothed)]
        line, = ax.plot(steps, mean, label=f"{label(method)} ({len(seeds)} seeds)")
        ax.fill_between(steps, low, high, alpha=0.2, color=line.get_color())
        raw = [statistics.mean(col) for col in zip(*(v[:length] for _, v in seeds.values()))]
        ax.plot(steps, raw, color=line.get_color(), linewidth=0.8, alpha=0.5, linestyle=":")
    ax.set(title=task, xlabel="env steps", ylabel="eval success rate", ylim=(-0.02, 1.02))
    ax.grid(alpha=0.3)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.16), fontsize=7, frameon=False)  # never over a curve
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def table_rows(task: str, runs: dict, thresholds=(0.8, 0.9)) -> list[str]:
    """One row per method: steps to each threshold, final / held / best success, ratio vs TD3 at the first."""
    rows, medians = [], {}
    dashes = " | ".join("–" for _ in thresholds)
    for method, seeds in runs.items():
        if method.startswith("controller"):
            values = [c[1][0] for c in seeds.values()]
            rows.append(f"| {task} | {label(method)} | {dashes} | {statistics.median(values):.2f} | – | – | – "
                        f"| {len(values)} |")
            continue
        budgets = [s[-1] for s, _ in seeds.values()]
        cells = []
        for threshold in thresholds:
            text, med = fmt_steps([steps_to(s, v, threshold) for s, v in seeds.values()], budgets)
            cells.append(text)
            medians[(method, threshold)] = med
        final = statistics.median(v[-1] for _, v in seeds.values())
        held = statistics.median(statistics.mean(v[-HELD_EVALS:]) for _, v in seeds.values())
        best = statistics.median(max(v) for _, v in seeds.values())
        rows.append(f"| {task} | {label(method)} | {' | '.join(cells)} | {final:.2f} | {held:.2f} "
                    f"| {best:.2f} "
                    f"| RATIO[{method}] | {len(seeds)} |")
    for i, row in enumerate(rows):
        if "RATIO[" in row:
            method = row.split("RATIO[")[1].split("]")[0]  # method names may hold spaces
            ratio = "–"
            if method != "td3":
                ours, theirs = medians.get((method, thresholds[0])), medians.get(("td3", thresholds[0]))
                budget = max(s[-1] for s, _ in runs.get("td3", {0: ([0], [0])}).values())
                if ours is not None and theirs:
                    ratio = f"{ours / theirs:.2f}"
                elif ours is not None and "td3" in runs:
                    ratio = f"< {ours / budget:.2f} (TD3 never reached {thresholds[0]})"
            rows[i] = row.replace(f"RATIO[{method}]", ratio)
    return rows


def parse_window(text: str) -> tuple[int, int]:
    """``"42500-60000"`` -> ``(42500, 60000)``: a stretch of env steps, both ends included."""
    try:
        low, high = (int(x) for x in text.split("-"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"window {text!r} is not LOW-HIGH in env steps, e.g. 42500-60000") from None
    if low > high:
        raise argparse.ArgumentTypeError(f"window {text!r} starts after it ends")
    return low, high


def window_mean(curve: tuple[list[int], list[float]], low: int, high: int) -> float | None:
    inside = [v for s, v in zip(*curve) if low <= s <= high]
    return statistics.mean(inside) if inside else None


def window_rows(task: str, runs: dict, windows: list[tuple[int, int]]) -> list[str]:
    """One row per method: each seed's mean eval per window, "0.72/0.81/0.73" (seeds ascending; "–" no evals)."""
    rows = []
    for method, seeds in runs.items():
        if method.startswith("controller"):
            continue
        cells = []
        for low, high in windows:
            means = [window_mean(seeds[seed], low, high) for seed in sorted(seeds)]
            cells.append("/".join("–" if m is None else f"{m:.2f}" for m in means))
        rows.append(f"| {task} | {label(method)} | {' | '.join(cells)} | {len(seeds)} |")
    return rows


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--results", default=str(ROOT / "benchmarks" / "results"))
    p.add_argument("--also", nargs="*", default=[],
                   help="more results folders whose runs join the same tasks' figures and rows (e.g. ablations "
                        "beside a baseline sweep); outputs still go to --results")
    p.add_argument("--also-methods", nargs="*", default=None,
                   help="take only these methods from the --also folders (e.g. 'td3 controller': baselines from "
                        "an earlier sweep beside a rerun of the method)")
    p.add_argument("--tasks", nargs="*", default=None, help="only these tasks (default: every task found)")
    p.add_argument("--windows", nargs="*", type=parse_window, default=[], metavar="LOW-HIGH",
                   help="also tabulate each seed's mean eval over these stretches of env steps")
    p.add_argument("--thresholds", nargs="+", type=float, default=[0.8, 0.9], metavar="SUCCESS",
                   help="eval success levels for the steps-to columns; the TD3 ratio uses the first")
    p.add_argument("--include-stopped", action="store_true",
                   help="also runs stopped by --stop-after, up to their last checkpoint (labelled '(stopped)')")
    args = p.parse_args(argv)
    results = Path(args.results)
    folders = [results, *map(Path, args.also)]

    def runs_of(folder: Path, task: str | None = None) -> list[Path]:
        runs = reported_runs(folder, task, include_stopped=args.include_stopped)
        if folder == results or args.also_methods is None:
            return runs
        return [r for r in runs if r.name.rsplit("-s", 1)[0] in args.also_methods]

    steps_to_cells = " | ".join(f"steps to {t}" for t in args.thresholds)
    lines = [f"| task | method | {steps_to_cells} | final success (median) "
             f"| mean of last {HELD_EVALS} evals (median) | best eval (median) "
             f"| steps-to-{args.thresholds[0]} ratio vs TD3 | seeds |",
             "|---|---|" + "---|" * (len(args.thresholds) + 5)]
    window_lines = ["| task | method | " + " | ".join(f"mean eval {lo}–{hi}" for lo, hi in args.windows)
                    + " | seeds |", "|---|---|" + "---|" * (len(args.windows) + 1)]
    found = {d.name for folder in folders for d in folder.iterdir() if d.is_dir()}
    tasks = sorted(found & set(args.tasks) if args.tasks else found)
    for task in tasks:
        runs = collect([r for folder in folders for r in runs_of(folder, task)])
        if not runs:
            continue
        plot_task(task, runs, results / f"{task}.png")
        lines += table_rows(task, runs, args.thresholds)
        window_lines += window_rows(task, runs, args.windows)
    commands = sorted({(r / "command.txt").read_text().strip().replace(f"{ROOT}/", "")
                       for folder in folders for task in tasks for r in runs_of(folder, task)
                       if (r / "command.txt").exists()})
    text = "\n".join(lines) + "\n"
    if args.windows:
        text += "\nEach seed's mean eval per window of env steps (seeds in ascending order):\n\n" + \
            "\n".join(window_lines) + "\n"
    text += "\nCommands, one per run (the controller alone: `python benchmarks/sweep.py --methods " + \
        "controller`):\n\n" + "\n".join(f"    python {c}" for c in commands) + "\n"
    (results / "results.md").write_text(text)
    print(text)


if __name__ == "__main__":
    main()
