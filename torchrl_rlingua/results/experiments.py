"""Experiments as files: ``benchmarks/experiments/<name>.toml``, one per experiment.

::

    label = "RLingua + controller labels on the policy's steps (--lambda-label 5)"   # legend and table text
    description = "what was run, and why"
    finding = "one line of what it showed"                          # optional; INDEX.md shows it
    preset = "paper"                                                # paper, best, or a preset .toml file
    tasks = ["PandaPush"]
    methods = ["rlingua", "td3", "controller"]                      # controller: the controller alone
    seeds = [0, 1, 2]                                               # or per method: {rlingua = [0, 1], td3 = [0]}
    budget = 40000                                                  # env steps, or per task: {PandaReach = 3000}
    eval_interval = 2000                                            # or per task
    eval_episodes = 50                                              # or per task
    controller_variant = "..."                                      # optional: a shipped controller variant
    date = "2026-12-16"                                             # optional: when it was run
    recorded_at = ["11efa33"]                                       # optional: commits that recorded the results
    migrated_from = ["benchmarks/results_push_v2, tag -label5"]     # optional: where the runs were before
    notes = ["..."]                                                 # optional: caveats a reader needs

    [overrides]                                                     # TrainConfig fields, as `rlingua train` flags
    lambda_label = 5.0

    [report]                                                        # optional
    compare = ["push-40k:td3,controller"]                           # other experiments' runs in the same figure
    windows = ["42500-60000"]                                       # mean eval per stretch of env steps, per seed
    thresholds = [0.8, 0.9]                                         # the steps-to columns of the tables

Runs live under ``benchmarks/results/<task>/<experiment>/<method>-s<seed>/``. Every error is one
line naming the file and the key.
"""
from __future__ import annotations

import dataclasses
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional

from ..train.config import RUN_FIELDS, ConfigError, TrainConfig, convert, field_type, flag

METHODS = ("rlingua", "td3", "controller")
TRAINED_METHODS = ("rlingua", "td3")
METHOD_NAMES = {"rlingua": "RLingua", "td3": "TD3 (+HER on goal tasks)", "controller": "controller alone"}
REQUIRED = ("label", "description", "preset", "tasks", "methods", "seeds", "budget", "eval_interval",
            "eval_episodes")
OPTIONAL = ("finding", "overrides", "controller_variant", "date", "recorded_at", "migrated_from", "notes", "report")
REPORT_KEYS = ("compare", "windows", "thresholds")
#: Set by an experiment's own keys or by the sweep, so not allowed among its overrides.
NOT_OVERRIDES = (*RUN_FIELDS, "method", "total_steps", "eval_interval", "eval_episodes", "controller_variant",
                 "threads")
NAME = re.compile(r"^[a-z0-9][a-z0-9._-]*$")
RUN_NAME = re.compile(r"^(rlingua|td3|controller)-s(\d+)$")


class ExperimentError(ValueError):
    """An experiment file is invalid; the message is one line naming the file and the key."""


@dataclass(frozen=True)
class Compare:
    """Another experiment whose runs join this one's figure and tables (all its methods, or these)."""

    experiment: str
    methods: Optional[tuple] = None

    def __str__(self) -> str:
        return self.experiment + (":" + ",".join(self.methods) if self.methods else "")

    @classmethod
    def parse(cls, text: str) -> "Compare":
        name, _, methods = text.partition(":")
        return cls(name, tuple(m for m in methods.split(",") if m) or None)


@dataclass
class Experiment:
    """One experiment file, validated (see the module docstring)."""

    name: str
    path: Path
    label: str
    description: str
    preset: str
    tasks: tuple
    methods: tuple
    seeds: dict  # method -> tuple of seeds
    budget: dict  # task -> env steps
    eval_interval: dict  # task -> env steps
    eval_episodes: dict  # task -> episodes
    overrides: dict = field(default_factory=dict)
    controller_variant: Optional[str] = None
    finding: str = ""
    date: str = ""
    recorded_at: tuple = ()
    migrated_from: tuple = ()
    notes: tuple = ()
    compare: tuple = ()  # Compare, ...
    windows: tuple = ()  # (low, high), ...
    thresholds: tuple = (0.8, 0.9)

    @property
    def trained_methods(self) -> tuple:
        return tuple(m for m in self.methods if m in TRAINED_METHODS)

    def runs(self) -> list[tuple[str, str, int]]:
        """``(task, method, seed)`` of every run the experiment declares."""
        return [(task, method, seed) for task in self.tasks for method in self.methods for seed in self.seeds[method]]

    def run_dir(self, results: str | Path, task: str, method: str, seed: int) -> Path:
        return Path(results) / task / self.name / f"{method}-s{seed}"

    def method_label(self, method: str) -> str:
        """Legend and table text of this experiment's ``method`` curve."""
        if method == "controller":
            return METHOD_NAMES["controller"]
        if len(self.trained_methods) <= 1:
            return self.label
        return f"{self.label}: {METHOD_NAMES[method]}"

    def train_flags(self, task: str, method: str, seed: int) -> list[str]:
        """The ``rlingua train`` flags of one run (without ``--out`` and the invocation's own flags)."""
        flags = ["--preset", self.preset, "--task", task, "--seed", str(seed), "--total-steps", str(self.budget[task]),
                 "--eval-interval", str(self.eval_interval[task]), "--eval-episodes", str(self.eval_episodes[task])]
        if method == "td3":
            flags += ["--method", "td3"]
        if self.controller_variant:
            flags += ["--controller-variant", self.controller_variant]
        for name, value in self.overrides.items():
            flags += override_flags(name, value)
        return flags


def override_flags(name: str, value) -> list[str]:
    """``rlingua train`` flags that set field ``name`` to ``value``."""
    base, _, is_list, _ = field_type(TrainConfig, name)
    if value is None:
        return [flag(name), "none"]
    if base is bool and not is_list:
        return [flag(name) if value else "--no-" + flag(name)[2:]]
    if is_list:
        return [flag(name), *(str(v) for v in value)]
    return [flag(name), str(value)]


def _fail(path: Path, key: str, why: str):
    raise ExperimentError(f"{path}: {key}: {why}")


def _per_task(path: Path, key: str, value, tasks: tuple) -> dict:
    """An int for every task, or a ``{task: int}`` table naming each task."""
    if isinstance(value, dict):
        missing, extra = set(tasks) - set(value), set(value) - set(tasks)
        if missing or extra:
            _fail(path, key, f"a per-task table must name each task exactly: "
                             f"missing {sorted(missing)}, not a task here {sorted(extra)}")
        out = {}
        for task, v in value.items():
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                _fail(path, f"{key}.{task}", f"must be a whole number >= 1, got {v!r}")
            out[task] = v
        return out
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        _fail(path, key, f"must be a whole number >= 1 or a per-task table, got {value!r}")
    return {task: value for task in tasks}


def _seed_list(path: Path, key: str, value) -> tuple:
    if (not isinstance(value, list) or not value
            or any(isinstance(s, bool) or not isinstance(s, int) or s < 0 for s in value)):
        _fail(path, key, f"must be a non-empty list of seeds (whole numbers >= 0), got {value!r}")
    if len(set(value)) != len(value):
        _fail(path, key, f"names a seed twice: {value!r}")
    return tuple(value)


def _strings(path: Path, key: str, value) -> tuple:
    if isinstance(value, str):
        value = [value]
    if not isinstance(value, list) or any(not isinstance(v, str) for v in value):
        _fail(path, key, f"must be a list of strings, got {value!r}")
    return tuple(value)


def parse_window(text: str) -> tuple[int, int]:
    """``"42500-60000"`` -> ``(42500, 60000)``: a stretch of env steps, both ends included."""
    try:
        low, high = (int(x) for x in str(text).split("-"))
    except ValueError:
        raise ValueError(f"window {text!r} is not LOW-HIGH in env steps, e.g. 42500-60000") from None
    if low > high:
        raise ValueError(f"window {text!r} starts after it ends")
    return low, high


def load_experiment(path: str | Path, root: str | Path | None = None) -> Experiment:
    """Read and validate one experiment file; ``root`` (the repository, default ``path``'s
    ``../..``) is where a preset file's relative path starts."""
    path = Path(path)
    root = Path(root) if root is not None else path.resolve().parents[2]
    try:
        data = tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise ExperimentError(f"{path}: no such experiment file") from None
    except tomllib.TOMLDecodeError as err:
        raise ExperimentError(f"{path}: not valid TOML ({err})") from None
    name = path.stem
    if not NAME.match(name):
        _fail(path, "name", f"the file name {name!r} must be lower-case letters, digits, '.', '_' or '-'")
    unknown = set(data) - set(REQUIRED) - set(OPTIONAL)
    if unknown:
        _fail(path, sorted(unknown)[0], f"not an experiment key (keys: {', '.join(REQUIRED + OPTIONAL)})")
    for key in REQUIRED:
        if key not in data:
            _fail(path, key, "missing")
    for key in ("label", "description", "finding", "date", "controller_variant"):
        if key in data and (not isinstance(data[key], str) or (key == "label" and not data[key].strip())):
            _fail(path, key, f"must be a{' non-empty' if key == 'label' else ''} string, got {data[key]!r}")

    from ..tasks import UnknownTaskError, get_task

    tasks = data["tasks"]
    if not isinstance(tasks, list) or not tasks or any(not isinstance(t, str) for t in tasks):
        _fail(path, "tasks", f"must be a non-empty list of task names, got {tasks!r}")
    for task in tasks:
        try:
            get_task(task)
        except UnknownTaskError as err:
            _fail(path, "tasks", str(err).splitlines()[0])
    tasks = tuple(tasks)

    methods = data["methods"]
    if not isinstance(methods, list) or not methods or any(m not in METHODS for m in methods):
        _fail(path, "methods", f"must be a non-empty list of {', '.join(METHODS)}, got {methods!r}")
    methods = tuple(methods)

    seeds = data["seeds"]
    if isinstance(seeds, dict):
        if set(seeds) != set(methods):
            _fail(path, "seeds", f"a per-method table must name each method exactly ({', '.join(methods)}), "
                                 f"got {sorted(seeds)}")
        seeds = {m: _seed_list(path, f"seeds.{m}", seeds[m]) for m in methods}
    else:
        seeds = {m: _seed_list(path, "seeds", seeds) for m in methods}

    preset = data["preset"]
    if not isinstance(preset, str) or not preset:
        _fail(path, "preset", f"must be paper, best or a preset .toml file, got {preset!r}")
    if preset not in ("paper", "best"):
        preset_path = Path(preset) if Path(preset).is_absolute() else root / preset
        if preset_path.suffix != ".toml" or not preset_path.exists():
            _fail(path, "preset", f"must be paper, best or an existing preset .toml file, got {preset!r}")

    overrides = data.get("overrides", {})
    if not isinstance(overrides, dict):
        _fail(path, "overrides", f"must be a table of rlingua train settings, got {overrides!r}")
    names = {f.name for f in dataclasses.fields(TrainConfig)}
    checked = {}
    for key, value in overrides.items():
        if key not in names:
            _fail(path, f"overrides.{key}", "not a setting of rlingua train (see rlingua train --help)")
        if key in NOT_OVERRIDES:
            _fail(path, f"overrides.{key}", "set by the experiment's own keys or by the sweep, not an override")
        try:
            checked[key] = convert(key, value)
        except ConfigError as err:
            _fail(path, f"overrides.{key}", str(err))

    report = data.get("report", {})
    if not isinstance(report, dict):
        _fail(path, "report", f"must be a table ({', '.join(REPORT_KEYS)}), got {report!r}")
    for key in set(report) - set(REPORT_KEYS):
        _fail(path, f"report.{key}", f"not a report key (keys: {', '.join(REPORT_KEYS)})")
    compare = []
    for item in _strings(path, "report.compare", report.get("compare", [])):
        entry = Compare.parse(item)
        if not NAME.match(entry.experiment) or any(m not in METHODS for m in entry.methods or ()):
            _fail(path, "report.compare", f"{item!r} is not EXPERIMENT or EXPERIMENT:METHOD,METHOD")
        compare.append(entry)
    windows = []
    for text in _strings(path, "report.windows", report.get("windows", [])):
        try:
            windows.append(parse_window(text))
        except ValueError as err:
            _fail(path, "report.windows", str(err))
    thresholds = report.get("thresholds", [0.8, 0.9])
    if (not isinstance(thresholds, list) or not thresholds
            or any(isinstance(t, bool) or not isinstance(t, (int, float)) or not 0 <= t <= 1 for t in thresholds)):
        _fail(path, "report.thresholds", f"must be a non-empty list of success levels in [0, 1], got {thresholds!r}")

    return Experiment(
        name=name, path=path, label=data["label"].strip(), description=data["description"].strip(), preset=preset,
        tasks=tasks, methods=methods, seeds=seeds,
        budget=_per_task(path, "budget", data["budget"], tasks),
        eval_interval=_per_task(path, "eval_interval", data["eval_interval"], tasks),
        eval_episodes=_per_task(path, "eval_episodes", data["eval_episodes"], tasks),
        overrides=checked, controller_variant=data.get("controller_variant"), finding=data.get("finding", "").strip(),
        date=data.get("date", ""), recorded_at=_strings(path, "recorded_at", data.get("recorded_at", [])),
        migrated_from=_strings(path, "migrated_from", data.get("migrated_from", [])),
        notes=_strings(path, "notes", data.get("notes", [])), compare=tuple(compare), windows=tuple(windows),
        thresholds=tuple(float(t) for t in thresholds))


def load_experiments(directory: str | Path, root: str | Path | None = None) -> dict[str, Experiment]:
    """Every ``*.toml`` of ``directory``, by name; a ``report.compare`` naming no experiment is an error."""
    directory = Path(directory)
    experiments = {p.stem: load_experiment(p, root) for p in sorted(directory.glob("*.toml"))}
    for exp in experiments.values():
        for entry in exp.compare:
            if entry.experiment not in experiments:
                _fail(exp.path, "report.compare", f"no experiment {entry.experiment!r} in {directory}")
    return experiments


def find_experiment(name_or_path: str, directory: str | Path, root: str | Path | None = None) -> Experiment:
    """An experiment by name (``<directory>/<name>.toml``) or by the path of its file."""
    path = Path(name_or_path)
    if path.suffix != ".toml":
        path = Path(directory) / f"{name_or_path}.toml"
    if not path.exists():
        known = ", ".join(sorted(p.stem for p in Path(directory).glob("*.toml"))) or "none"
        raise ExperimentError(f"{path}: no such experiment file (experiments in {directory}: {known})")
    return load_experiment(path, root)
