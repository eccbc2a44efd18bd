"""``rlingua report``: the benchmark report, from the experiment files and their run folders.

    rlingua report                                   # everything below, for every experiment
    rlingua report --experiments push-40k-label5     # only these experiments' figures and tables
    rlingua report --compare push-40k push-40k-label5 --tasks PandaPush   # side by side, one figure per task

Writes, under ``benchmarks/results/``:

* ``summary.csv``: one row per run of every experiment (see :data:`COLUMNS`);
* ``INDEX.md``: the experiments (label, tasks, seeds, budget, what each showed, links);
* ``<task>/<experiment>.png``: the paper's elements: success vs env steps, the mean over seeds, a
  min–max band across seeds, the mean of the debiased exponential moving averages (smoothing 0.95)
  thin and dashed (it lags on curves of tens of evals, so the raw mean leads), the controller alone
  as a black dashed line; the experiment's ``report.compare`` runs join it;
* ``<task>/<experiment>.md``: per curve the env steps to each threshold (median [min, max] over seeds;
  ">B" where no seed got there within its budget B), the first step from which the curve stays above
  the first threshold, the final, last-five-mean and best evals (medians), the steps ratio against
  TD3; each seed's mean eval per ``report.windows`` stretch; the held-out figures; each run's command.

An --eval-average run gives two curves, its averaged actor's and its live actor's (" (live actor)");
a run stopped before its budget is reported up to its last checkpoint, labelled " (stopped)"
(``--finished-only`` leaves such runs out of the figures and tables; summary.csv always lists them).
"""
from __future__ import annotations

import argparse
import csv
import statistics
import textwrap
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional

from .experiments import METHOD_NAMES, Compare, Experiment, ExperimentError, load_experiments, parse_window
from .runs import (HELD_EVALS, LIVE, RunRecord, experiment_runs, experiments_dir, repo_root, results_dir,
                   min_margin, run_metrics, stays_above, steps_to)

LIVE_ACTOR = " (live actor)"
AVERAGED_ACTOR = " (averaged actor)"
STOPPED = " (stopped)"
COLUMNS = ["experiment", "task", "method", "seed", "budget", "final_success", "last5_mean", "best_success",
           "steps_to_0.8", "steps_to_0.9", "min_after_0.8", "heldout_success", "heldout_live_success", "heldout_target_success",
           "live_last5_mean",
           "controller_success", "above_controller_from", "min_margin_after_20pct",
           "steps_per_s", "training_steps_per_s", "cpu",
           "last_step", "finished", "actor"]
#: What the summary.csv columns mean (also in INDEX.md).
COLUMN_DOCS = {
    "budget": "the run's total_steps", "final_success": "the last eval (50 or 20 deterministic episodes)",
    "last5_mean": f"mean of the last {HELD_EVALS} evals", "best_success": "the best eval",
    "steps_to_0.8": "env steps of the first eval >= 0.8 (empty: never)", "steps_to_0.9": "the same for 0.9",
    "min_after_0.8": "the lowest eval from the first eval >= 0.8 on (a late collapse; empty: never 0.8)",
    "heldout_success": "held-out success of the final weights (heldout.json; empty: not measured)",
    "heldout_live_success": "the same for the live actor (differs from heldout_success on runs that hand over "
                            "the averaged or the target actor)",
    "heldout_target_success": "the same for TD3's target actor (measured on every run with heldout.json, "
                              "handed over only by runs with --eval-target)",
    "live_last5_mean": "on --eval-average runs, the live actor's mean of the last evals (the same episodes; "
                       "equal to last5_mean where the run hands over the live actor)",
    "controller_success": "the run's controller alone: measured by the trainer at the start of the run, else "
                          "the controller runs of this experiment, a compared one or the most recent one on the task "
                          "with the same controller (the same seed where there is one)",
    "above_controller_from": "the first eval step from which every later eval is above controller_success "
                             "(empty: the last eval is not above it, or no controller figure)",
    "min_margin_after_20pct": "the lowest eval minus controller_success from 20 % of the budget on (negative: "
                              "that far below the controller at its worst; empty: no controller figure)",
    "steps_per_s": "env steps per second of the run's last invocation (summary.json)",
    "training_steps_per_s": "the same without the time spent evaluating (empty: not recorded)",
    "cpu": "the CPU it ran on (run.json; empty: not recorded)",
    "last_step": "env steps of the last eval (below budget: a stopped run)",
    "finished": "whether the run reached its budget",
    "actor": "the weights the run hands over, which the success columns describe: of those its evals played (live; "
             "the average with --eval-average; TD3's target actor with --eval-target), the one with the highest "
             "mean over the last five evals (chosen on training evals only)"}


@dataclass
class Series:
    """One curve of a figure: a method of an experiment over its seeds."""

    label: str
    experiment: str
    method: str
    curves: dict = field(default_factory=dict)  # seed -> (steps, values)
    budgets: dict = field(default_factory=dict)  # seed -> env steps of its last eval

    @property
    def controller(self) -> bool:
        return self.method == "controller"


def ema(values: list[float], smoothing: float = 0.95) -> list[float]:
    """TensorBoard-style debiased exponential moving average."""
    out, last, weight = [], 0.0, 0.0
    for v in values:
        last = smoothing * last + (1 - smoothing) * v
        weight = smoothing * weight + (1 - smoothing)
        out.append(last / weight)
    return out


def series_of(parts: list[tuple[Experiment, Optional[tuple]]], records: dict[str, list[RunRecord]],
              task: str, finished_only: bool = False) -> list[Series]:
    """The curves of ``task``'s figure: each (experiment, methods or None) in turn, its runs on ``task``
    grouped by method, stopped or not, averaged or live actor. One controller line per figure (the first found)."""
    out: dict[tuple, Series] = {}
    for exp, methods in parts:
        for r in records.get(exp.name, []):
            if r.task != task or (methods and r.method not in methods):
                continue
            if finished_only and not r.finished:
                continue
            stopped = STOPPED if (r.method != "controller" and not r.finished) else ""
            columns = [("success", AVERAGED_ACTOR), (LIVE, LIVE_ACTOR)] if r.averaged else [("success", "")]
            for column, suffix in columns:
                key = (exp.name, r.method, suffix, stopped)
                if key not in out:
                    out[key] = Series(exp.method_label(r.method) + suffix + stopped, exp.name, r.method)
                steps, values = r.curve(column)
                out[key].curves[r.seed] = (steps, values)
                out[key].budgets[r.seed] = steps[-1]  # the steps it ran: a stopped run's last checkpoint
    lead = parts[0][0] if parts else None
    by_name = {e.name: e for e, _ in parts}
    series, seen_controller = [], False
    for s in out.values():
        if s.controller:
            if seen_controller or (lead is not None and not same_controller(by_name[s.experiment], lead)):
                continue
            seen_controller = True
        series.append(s)
    if not seen_controller and lead is not None:  # no controller runs: the trainer's own start-of-run figures
        own = {r.seed: r.own_controller_success for r in records.get(lead.name, [])
               if r.task == task and r.own_controller_success is not None}
        if own:
            line = Series(METHOD_NAMES["controller"] + " (measured at the start of each run)", lead.name, "controller")
            line.curves = {seed: ([0], [value]) for seed, value in own.items()}
            line.budgets = {seed: 0 for seed in own}
            series.append(line)
    labels = [s.label for s in series]
    for s in series:  # the same text from two experiments: say which is which
        if labels.count(s.label) > 1:
            s.label += f" [{s.experiment}]"
    return series


# -- figures -----------------------------------------------------------------------------------------


def draw(ax, title: str, series: list[Series], legend: bool = True, colors: Optional[dict] = None) -> None:
    """The paper's elements on one axis: per series the mean over seeds (solid), the min–max band
    across seeds, and the mean of the seeds' debiased EMA-0.95 curves (thin, dashed); the controller
    alone as a black dashed line. The raw mean leads: with evals every few thousand steps a curve has
    tens of points, over which an EMA of 0.95 lags by ~20 of them. ``colors`` (series label -> colour)
    keeps a series' colour the same on every panel of a multi-panel figure."""
    import matplotlib.ticker

    for s in series:
        if s.controller:
            mean = statistics.mean(c[1][0] for c in s.curves.values())
            ax.axhline(mean, color="k", linestyle="--", label=f"{s.label} ({mean:.2f})")
            continue
        length = min(len(steps) for steps, _ in s.curves.values())
        steps = list(s.curves.values())[0][0][:length]
        curves = [v[:length] for _, v in s.curves.values()]
        mean = [statistics.mean(col) for col in zip(*curves)]
        n = len(s.curves)
        color = (colors or {}).get(s.label.replace(STOPPED, ""))
        line, = ax.plot(steps, mean, label=f"{s.label} ({n} seed{'s' if n > 1 else ''})", color=color)
        if n > 1:
            ax.fill_between(steps, [min(col) for col in zip(*curves)], [max(col) for col in zip(*curves)],
                            alpha=0.2, color=line.get_color())
        smoothed = [statistics.mean(col) for col in zip(*(ema(v) for v in curves))]
        ax.plot(steps, smoothed, color=line.get_color(), linewidth=0.8, alpha=0.6, linestyle="--")
    ax.set(title=title, xlabel="env steps", ylabel="eval success rate", ylim=(-0.02, 1.02))
    ax.xaxis.set_major_formatter(matplotlib.ticker.FuncFormatter(
        lambda x, _: f"{x / 1000:g}k" if abs(x) >= 1000 else f"{x:g}"))
    ax.grid(alpha=0.3)
    if legend:
        handles, labels = ax.get_legend_handles_labels()
        labels = ["\n".join(textwrap.wrap(label, 110)) for label in labels]
        below = ax.legend(handles, labels, loc="upper center", bbox_to_anchor=(0.5, -0.16), fontsize=7,
                          frameon=False)  # never over a curve
        below.set_in_layout(False)  # long labels must not squeeze the axes (plot() saves the legend with them)


def plot(title: str, series: list[Series], out: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5.5, 3.8 + 0.17 * len(series)))  # room for the legend below the axes
    draw(ax, title, series)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    legends = [a.get_legend() for a in fig.axes if a.get_legend() is not None]
    fig.savefig(out, dpi=110, bbox_inches="tight", bbox_extra_artists=legends)
    plt.close(fig)
    return out


# -- tables ------------------------------------------------------------------------------------------


def fmt_steps(values: list[Optional[int]], budgets: list[int]) -> tuple[str, Optional[float]]:
    """"median [min, max]" over seeds; ">budget" when no seed got there (">lo–hi" if their budgets differ)."""
    reached = [v for v in values if v is not None]
    if not reached:
        low, high = min(budgets), max(budgets)
        return (f">{high}" if low == high else f">{low}–{high}"), None
    if len(reached) < len(values):
        return f"{len(reached)}/{len(values)} seeds: median of those {statistics.median(reached):.0f}", None
    med = statistics.median(reached)
    return f"{med:.0f} [{min(reached)}, {max(reached)}]", med


def table_header(thresholds) -> list[str]:
    cells = " | ".join(f"steps to {t}" for t in thresholds)
    return [f"| task | method | {cells} | stays ≥ {thresholds[0]} from | final success (median) "
            f"| mean of last {HELD_EVALS} evals (median) | best eval (median) "
            f"| steps-to-{thresholds[0]} ratio vs TD3 | seeds |",
            "|---|---|" + "---|" * (len(thresholds) + 6)]


def table_rows(task: str, series: list[Series], thresholds=(0.8, 0.9)) -> list[str]:
    """One row per curve: steps to each threshold, where it stays above the first, final / held / best
    success, the ratio of its median steps to the first threshold against TD3's."""
    dashes = " | ".join("–" for _ in thresholds)
    td3 = next((s for s in series if s.method == "td3" and not s.label.endswith((STOPPED, LIVE_ACTOR))), None)
    td3_median = None
    if td3 is not None:
        td3_median = fmt_steps([steps_to(*c, thresholds[0]) for c in td3.curves.values()],
                               list(td3.budgets.values()))[1]
    rows = []
    for s in series:
        if s.controller:
            values = [c[1][0] for c in s.curves.values()]
            rows.append(f"| {task} | {s.label} | {dashes} | – | {statistics.median(values):.2f} | – | – | – "
                        f"| {len(values)} |")
            continue
        budgets = list(s.budgets.values())
        cells, median = [], None
        for i, level in enumerate(thresholds):
            text, med = fmt_steps([steps_to(*c, level) for c in s.curves.values()], budgets)
            cells.append(text)
            median = med if i == 0 else median
        held = fmt_steps([stays_above(*c, thresholds[0]) for c in s.curves.values()], budgets)[0]
        final = statistics.median(v[-1] for _, v in s.curves.values())
        last = statistics.median(statistics.mean(v[-HELD_EVALS:]) for _, v in s.curves.values())
        best = statistics.median(max(v) for _, v in s.curves.values())
        ratio = "–"
        if td3 is not None and s is not td3 and s.method != "td3":
            if median is not None and td3_median:
                ratio = f"{median / td3_median:.2f}"
            elif median is not None:
                ratio = f"< {median / max(td3.budgets.values()):.2f} (TD3 never reached {thresholds[0]})"
        rows.append(f"| {task} | {s.label} | {' | '.join(cells)} | {held} | {final:.2f} | {last:.2f} | {best:.2f} "
                    f"| {ratio} | {len(s.curves)} |")
    return rows


def window_mean(curve: tuple[list[int], list[float]], low: int, high: int) -> Optional[float]:
    inside = [v for s, v in zip(*curve) if low <= s <= high]
    return statistics.mean(inside) if inside else None


def window_rows(task: str, series: list[Series], windows) -> list[str]:
    """One row per curve: each seed's mean eval per window, "0.72/0.81/0.73" (seeds ascending; "–" no evals)."""
    rows = []
    for s in series:
        if s.controller:
            continue
        cells = []
        for low, high in windows:
            means = [window_mean(s.curves[seed], low, high) for seed in sorted(s.curves)]
            cells.append("/".join("–" if m is None else f"{m:.2f}" for m in means))
        rows.append(f"| {task} | {s.label} | {' | '.join(cells)} | {len(s.curves)} |")
    return rows


def heldout_sets(records: list[RunRecord]) -> tuple[str, ...]:
    """The weight sets of the held-out table: ``best`` only where a run kept best weights (``keep_best``)."""
    kept = any("best" in r.heldout.get("heldout", {}) for r in records if r.heldout)
    return ("live", "target", "average", "best") if kept else ("live", "target", "average")


def heldout_rows(records: list[RunRecord]) -> list[str]:
    rows = []
    for r in records:
        if not r.heldout:
            continue
        entries = [*r.heldout.get("earlier", []), {"step": r.heldout.get("step"), "heldout": r.heldout["heldout"]}]
        for entry in entries:
            sets = entry["heldout"]
            cells = [f"{sets[k]['success']:.3f}" if k in sets else "–" for k in heldout_sets(records)]
            if "best" in sets and r.best:
                cells[-1] += f" ({r.best['weights']} at {r.best['step']})"
            controller = r.heldout.get("controller")
            cells.append(f"{controller['success']:.3f}" if controller else "–")
            episodes = max(v.get("episodes", 0) for v in sets.values())
            rows.append(f"| {r.path.parent.name}/{r.path.name} | {entry.get('step')} | {' | '.join(cells)} "
                        f"| {episodes} |")
    return rows


def failure_rows(records: list[RunRecord]) -> list[str]:
    """How the failed held-out episodes failed: the deployed weights and the controller on the same episodes
    (the shares of the failed episodes, then the object's final distance to its goal)."""
    rows = []
    for r in records:
        if not r.heldout:
            continue
        played = [(r.deployed, r.heldout["heldout"].get(r.deployed)), ("controller", r.heldout.get("controller"))]
        for who, entry in played:
            if not entry or "failures" not in entry:
                continue
            f = entry["failures"]
            diag = f["diagnostics"]
            shares = ", ".join(f"{k[5:]} {v:.2f}" for k, v in sorted(diag.items()) if k.startswith("frac_"))
            distances = ", ".join(f"{k.split('/')[1]} {v:.3f}" for k, v in sorted(diag.items())
                                  if k.startswith("final_dist/") and "gripper" not in k)
            rows.append(f"| {r.path.parent.name}/{r.path.name} | {who} | {f['failed']} of {f['episodes']} "
                        f"| {shares or '–'} | {distances or '–'} |")
    return rows


def command_lines(root: Path, records: list[RunRecord]) -> list[str]:
    lines = []
    for r in records:
        cmd = r.path / "command.txt"
        if cmd.exists():
            lines += [f"    {line}" for line in cmd.read_text().splitlines() if line.strip()]
    return lines


def markdown(title: str, exps: list[Experiment], task: str, series: list[Series], records: list[RunRecord],
             root: Path, thresholds, windows) -> str:
    lead = exps[0]
    text = [f"# {title}", "", "Generated by `rlingua report` from the experiment files and run folders; do not edit.",
            ""]
    for exp in exps:
        text += [f"**{exp.name}** ([experiment file](../../experiments/{exp.name}.toml)): {exp.label}. "
                 f"{exp.description}", ""]
        if exp.finding:
            text += [f"What it showed: {exp.finding}", ""]
    text += [*table_header(thresholds), *table_rows(task, series, thresholds), ""]
    if windows:
        text += ["Each seed's mean eval per window of env steps (seeds in ascending order):", "",
                 "| task | method | " + " | ".join(f"mean eval {lo}–{hi}" for lo, hi in windows) + " | seeds |",
                 "|---|---|" + "---|" * (len(windows) + 1), *window_rows(task, series, windows), ""]
    held = heldout_rows(records)
    if held:
        sources = sorted({r.heldout.get("source", "rlingua eval") for r in records if r.heldout})
        text += ["Held-out success of the checkpointed weights (`rlingua eval RUN --episodes 200`: eval rounds "
                 "1000, 1001, ... of the run's seed, 50 episodes each, which no training-time eval uses):", "",
                 "| run | step | live | TD3 target | averaged | " + ("best kept | " if "best" in heldout_sets(records) else "")
                 + "controller alone | episodes |",
                 "|---|---|---|---|---|" + ("---|" if "best" in heldout_sets(records) else "") + "---|---|", *held, "",
                 "Source: " + "; ".join(sources), ""]
    failures = failure_rows(records)
    if failures:
        text += ["How the failed held-out episodes failed (`rlingua eval`; the weights the run hands over, and the "
                 "controller alone on the same episodes; shares of the failed episodes, then the object's final "
                 "distance to its goal in m, their mean):", "",
                 "| run | played by | failed | shares | final distance |", "|---|---|---|---|---|", *failures, ""]
    notes = [n for exp in exps for n in exp.notes]
    if notes:
        text += ["Notes:", "", *[f"* {n}" for n in notes], ""]
    commands = command_lines(root, records)
    if commands:
        text += ["Commands, one block per run (each run's `command.txt`; the controller alone: "
                 f"`python benchmarks/sweep.py {lead.name} --methods controller`):", "", *commands, ""]
    return "\n".join(text)


# -- summary.csv and INDEX.md ---------------------------------------------------------------------------


def same_controller(a: Experiment, b: Experiment) -> bool:
    """Whether two experiments train with the same controller (the same shipped variant and file)."""
    return (a.controller_variant, a.overrides.get("controller")) == (b.controller_variant, b.overrides.get("controller"))


def controller_success(record: RunRecord, exp: Experiment, experiments: dict[str, Experiment],
                       records: dict[str, list[RunRecord]]) -> Optional[float]:
    """The run's controller alone: the trainer's own measurement at the start of the run, else the
    controller runs of this experiment, a compared one or the most recent experiment on the task
    (``date``, then name) with the same controller; the same seed where it has one, else the mean
    over its seeds."""
    if record.own_controller_success is not None:
        return record.own_controller_success
    order = [exp.name, *(c.experiment for c in exp.compare)]
    others = sorted(n for n, e in experiments.items() if record.task in e.tasks and n not in order)
    order += sorted(others, key=lambda n: experiments[n].date, reverse=True)  # the most recent first
    for name in order:
        if name not in experiments or not same_controller(experiments[name], exp):
            continue
        runs = [r for r in records.get(name, []) if r.method == "controller" and r.task == record.task]
        if runs:
            same = [r for r in runs if r.seed == record.seed]
            chosen = same or runs
            return statistics.mean(r.curve()[1][-1] for r in chosen)
    return None


def fmt_cell(value) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return f"{round(value, 4):g}"
    return str(value)


def summary_rows(experiments: dict[str, Experiment], records: dict[str, list[RunRecord]]) -> list[dict]:
    rows = []
    for name, exp in experiments.items():
        for r in records.get(name, []):
            m = run_metrics(r)
            if r.method != "controller":
                c = m["controller_success"] = controller_success(r, exp, experiments, records)
                if c is not None:
                    m["above_controller_from"] = stays_above(*r.curve(), c + 1e-9)  # strictly above
                    if m.get("budget"):
                        m["min_margin_after_20pct"] = min_margin(*r.curve(), c, 0.2 * m["budget"])
            rows.append({"experiment": name, "task": r.task, "method": r.method, "seed": r.seed,
                         **{k: m.get(k) for k in COLUMNS if k not in ("experiment", "task", "method", "seed")}})
    return sorted(rows, key=lambda row: (row["experiment"], row["task"], row["method"], row["seed"]))


def write_summary(path: Path, rows: list[dict]) -> Path:
    with open(path, "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(COLUMNS)
        for row in rows:
            writer.writerow([fmt_cell(row[c]) for c in COLUMNS])
    return path


def _budget_text(exp: Experiment) -> str:
    values = sorted(set(exp.budget.values()))
    if len(values) == 1:
        return f"{values[0]:,}".replace(",", " ")
    return ", ".join(f"{t} {b:,}".replace(",", " ") for t, b in exp.budget.items())


def _seeds_text(exp: Experiment) -> str:
    distinct = {tuple(v) for v in exp.seeds.values()}
    if len(distinct) == 1:
        return ", ".join(map(str, next(iter(distinct))))
    return "; ".join(f"{m} {', '.join(map(str, s))}" for m, s in exp.seeds.items())


def index_markdown(root: Path, experiments: dict[str, Experiment], records: dict[str, list[RunRecord]]) -> str:
    results = results_dir(root)
    from ..tasks import task_names

    registered = list(task_names())
    tasks = sorted({t for exp in experiments.values() for t in exp.tasks},
                   key=lambda t: (registered.index(t) if t in registered else len(registered), t))
    n_runs = sum(len(v) for v in records.values())
    text = ["# Benchmark results", "",
            "Generated by `rlingua report` from `benchmarks/experiments/*.toml` and the run folders "
            "`benchmarks/results/<task>/<experiment>/<method>-s<seed>/`; do not edit. How to declare and run an "
            "experiment: [benchmarks/README.md](../README.md).", "",
            f"{len(experiments)} experiments, {n_runs} runs. One row per run, with its figures, in "
            "[summary.csv](summary.csv):", ""]
    text += [f"* `{c}`: {COLUMN_DOCS[c]}" for c in COLUMNS if c in COLUMN_DOCS]
    text += [""]
    for task in tasks:
        text += [f"## {task}", "", "| experiment | label | seeds | budget | what it showed | figure, table |",
                 "|---|---|---|---|---|---|"]
        for exp in sorted((e for e in experiments.values() if task in e.tasks),
                          key=lambda e: (e.budget[task], e.date, e.name)):
            have = [r for r in records.get(exp.name, []) if r.task == task]
            links = (f"[png]({task}/{exp.name}.png), [md]({task}/{exp.name}.md)"
                     if (results / task / f"{exp.name}.png").exists() else "–")
            stopped = sum(1 for r in have if not r.finished and r.method != "controller")
            runs = f"{len(have)} run{'s' if len(have) != 1 else ''}" + (f", {stopped} stopped" if stopped else "")
            text.append(f"| [{exp.name}](../experiments/{exp.name}.toml) | {exp.label} ({runs}) | {_seeds_text(exp)} "
                        f"| {_budget_text(exp)} | {exp.finding or '–'} | {links} |")
        text.append("")
    extra = [("free_success.md", "the do-nothing floor: zero-action eval success per task "
                                 "(`python benchmarks/free_success.py`)"),
             ("speed.json", "`benchmarks/speed.py` on an AMX Xeon (env steps/s against stable-baselines3)"),
             ("speed_epyc_avx2.json", "`benchmarks/speed.py` on an AVX2-only AMD EPYC")]
    present = [(f, what) for f, what in extra if (results / f).exists()]
    if present:
        text += ["## Other measurements", "", *[f"* [{f}]({f}): {what}" for f, what in present], ""]
    moved = [(src, exp.name) for exp in experiments.values() for src in exp.migrated_from]
    if moved:
        text += ["## Where the earlier result folders went", "", "| earlier folder (and method tag) | experiment |",
                 "|---|---|", *[f"| {src} | [{name}](../experiments/{name}.toml) |" for src, name in sorted(moved)], ""]
    return "\n".join(text)


# -- the command ------------------------------------------------------------------------------------


def _figure(root, title, exps, parts, task, records, thresholds, windows, finished_only, stem, figures=True):
    results = results_dir(root)
    series = series_of(parts, records, task, finished_only)
    task_records = [r for exp, methods in parts for r in records.get(exp.name, [])
                    if r.task == task and (not methods or r.method in methods)]
    if not task_records:
        return []
    out = []
    if figures:
        out.append(plot(title, series, results / task / f"{stem}.png"))
    md = results / task / f"{stem}.md"
    md.parent.mkdir(parents=True, exist_ok=True)
    md.write_text(markdown(title, exps, task, series, task_records, root, thresholds, windows))
    return out + [md]


def write_report(root: str | Path | None = None, *, experiments: Optional[list[str]] = None,
                 tasks: Optional[list[str]] = None, compare: Optional[list[str]] = None,
                 windows=None, thresholds=None, finished_only: bool = False, figures: bool = True) -> list[Path]:
    """Regenerate summary.csv and INDEX.md, and the figures and tables of ``experiments`` (default: all)
    on ``tasks`` (default: theirs); with ``compare``, one figure per task of those experiments side by
    side instead of each one's own. Returns the files written."""
    root = repo_root(root)
    if not experiments_dir(root).is_dir():  # not a checkout: write nothing there
        raise ExperimentError(f"{root} has no benchmarks/experiments/ folder: run rlingua report in the repository "
                              "or pass --root REPO")
    exps = load_experiments(experiments_dir(root), root)
    results = results_dir(root)
    records = {name: experiment_runs(exp, results) for name, exp in exps.items()}
    results.mkdir(parents=True, exist_ok=True)
    written = [write_summary(results / "summary.csv", summary_rows(exps, records))]
    for name in [*(experiments or []), *(Compare.parse(c).experiment for c in compare or [])]:
        if name not in exps:
            raise ExperimentError(f"{experiments_dir(root) / (name + '.toml')}: no such experiment "
                                  f"(known: {', '.join(exps)})")
    if compare:
        entries = [Compare.parse(c) for c in compare]
        chosen = [exps[c.experiment] for c in entries]
        parts = [(exps[c.experiment], c.methods) for c in entries]
        stem = "+".join(c.experiment for c in entries)
        for task in dict.fromkeys(t for e in chosen for t in e.tasks):
            if tasks and task not in tasks:
                continue
            written += _figure(root, f"{task}: {' vs '.join(c.experiment for c in entries)}", chosen, parts, task,
                               records, thresholds or chosen[0].thresholds, windows or chosen[0].windows,
                               finished_only, stem, figures)
    else:
        for name in experiments or list(exps):
            exp = exps[name]
            parts = [(exp, None), *((exps[c.experiment], c.methods) for c in exp.compare)]
            for task in exp.tasks:
                if tasks and task not in tasks:
                    continue
                written += _figure(root, f"{task}: {exp.name}", [exp], parts, task, records,
                                   thresholds or exp.thresholds, windows or exp.windows, finished_only, exp.name,
                                   figures)
    (results / "INDEX.md").write_text(index_markdown(root, exps, records))
    if not experiments and not compare and not tasks:  # the full report: the docs pages too
        from .pages import write_family_pages, write_task_pages

        written += write_task_pages(root, exps, records) + write_family_pages(root, exps, records, figures)
    return written + [results / "INDEX.md"]


def _window(text: str):
    try:
        return parse_window(text)
    except ValueError as err:
        raise argparse.ArgumentTypeError(str(err)) from None


def add_report_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--experiments", nargs="+", metavar="NAME", help="only these experiments' figures and tables "
                                                                    "(summary.csv and INDEX.md always cover all)")
    p.add_argument("--tasks", nargs="+", metavar="TASK", help="only these tasks' figures and tables")
    p.add_argument("--compare", nargs="+", metavar="NAME[:METHOD,...]",
                   help="one figure and table per task with these experiments side by side "
                        "(<task>/<A>+<B>.png), e.g. push-40k-label5 push-40k:td3,controller")
    p.add_argument("--windows", nargs="+", type=_window, metavar="LOW-HIGH",
                   help="each seed's mean eval over these stretches of env steps (default: the experiment's)")
    p.add_argument("--thresholds", nargs="+", type=float, metavar="SUCCESS",
                   help="success levels of the steps-to columns (default: the experiment's, else 0.8 0.9)")
    p.add_argument("--finished-only", action="store_true", help="leave runs stopped before their budget out of "
                                                                "the figures and tables")
    p.add_argument("--no-figures", action="store_true", help="tables, summary.csv and INDEX.md only")
    p.add_argument("--root", help="the repository (default: the current directory)")


def run(args: argparse.Namespace) -> list[Path]:
    return write_report(args.root, experiments=args.experiments, tasks=args.tasks, compare=args.compare,
                        windows=args.windows, thresholds=args.thresholds, finished_only=args.finished_only,
                        figures=not args.no_figures)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="rlingua report", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    add_report_arguments(p)
    args = p.parse_args(argv)
    try:
        written = run(args)
    except ExperimentError as err:
        print(f"rlingua report: error: {err}", file=sys.stderr)
        return 2
    print(f"wrote {len(written)} files under {results_dir(repo_root(args.root))}")
    return 0
