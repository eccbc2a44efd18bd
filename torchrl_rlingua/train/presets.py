"""Presets: recipes as data files shipped in the package (``presets/paper.toml``, ``presets/best.toml``).

* ``paper``: the RLingua paper's settings, one section per robot family (``[panda]``,
  ``[rlbench]``, ``[fetch]``; ``[default]`` for any other).
* ``best`` (the default): one section per task with the measured best recipe and its budget, on
  top of the family's ``paper`` section and of a ``[family.<family>]`` section where one recipe was
  measured to work across a family; a task with neither trains with ``paper``.
* a path to your own ``.toml``: applied on top of the family's ``paper`` section: its top-level
  keys for every task, then its ``[<task>]`` section (a section naming no registered task is an error).

Every section may carry ``about`` (one line: what it is and what it measured) and ``results``
(the result folders that justify it); the other keys are :class:`~.config.TrainConfig` fields.
"""
from __future__ import annotations

import dataclasses
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from .config import RUN_FIELDS, UNSAVED_BEFORE, ConfigError, TrainConfig, convert, flag, replay_capacity, validate
from .run_dir import read_run_json

PRESETS_DIR = Path(__file__).resolve().parent / "presets"
BUILTIN_PRESETS = ("best", "paper")
METADATA_KEYS = ("about", "results")


@dataclass
class ResolvedConfig:
    """A config and where its values came from."""

    config: TrainConfig
    preset: str
    sources: list = field(default_factory=list)  # [{"preset": "paper", "section": "panda", "about": ..., "results": [...]}]
    overrides: dict = field(default_factory=dict)  # the flags given
    #: transitions each replay buffer holds: ``buffer_size`` capped at ``total_steps`` when the run
    #: started (a resumed run keeps it, whatever its new ``total_steps``; run.json records it)
    replay_capacity: int = 0

    def __post_init__(self):
        self.replay_capacity = self.replay_capacity or replay_capacity(self.config)

    def to_dict(self) -> dict:
        return {"preset": self.preset, "sources": self.sources, "overrides": self.overrides}


def _read(path: Path) -> dict:
    try:
        return tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise ConfigError(f"--preset: no preset file {path}") from None
    except tomllib.TOMLDecodeError as err:
        raise ConfigError(f"--preset: {path} is not valid TOML ({err})") from None


def preset_table(name: str) -> dict:
    """The sections of a built-in preset (``"best"``, ``"paper"``)."""
    return _read(PRESETS_DIR / f"{name}.toml")


def _settings(section: dict, where: str) -> dict:
    names = {f.name for f in dataclasses.fields(TrainConfig)}
    out = {}
    for key, value in section.items():
        if key in METADATA_KEYS or isinstance(value, dict):
            continue
        if key not in names:
            raise ConfigError(f"--preset: {where} sets {key!r}, which is not a setting (see rlingua train --help)")
        if key in RUN_FIELDS:
            raise ConfigError(f"--preset: {where} sets {flag(key)}, which a preset may not set")
        try:
            out[key] = convert(key, value)
        except ConfigError as err:
            raise ConfigError(f"--preset: {where}: {err}") from None
    return out


def _source(preset: str, section_name: str, section: dict) -> dict:
    return {"preset": preset, "section": section_name, "about": section.get("about", ""),
            "results": list(section.get("results", []))}


#: Settings a resumed run may change: how far and how it goes on, not what it is.
RESUME_MAY_CHANGE = ("total_steps", "stop_after", "stop_at", "resume", "out", "progress", "threads", "compile",
                     "logger", "eval_interval", "eval_episodes", "checkpoint_interval", "sample_ahead")


def resolve(overrides: dict) -> ResolvedConfig:
    """The config of a run: defaults < family ``paper`` section < preset < ``overrides`` (the flags given).

    With ``resume`` and a run folder holding a ``config.json``, the run's own saved settings take
    the place of the defaults and presets: ``rlingua train --out RUN --resume`` continues the run as
    it was started. Only :data:`RESUME_MAY_CHANGE` may differ from them (e.g. a larger
    ``--total-steps``); a flag that contradicts another saved setting is an error.

    Raises :class:`~.config.ConfigError` for an unknown task or preset, or an invalid value.
    """
    from ..tasks import UnknownTaskError, get_task

    overrides = _typed(overrides)
    if overrides.get("resume"):
        resumed = _resolve_resumed(overrides)
        if resumed is not None:
            return resumed
    task = overrides.get("task", TrainConfig.task)
    try:
        spec = get_task(task)
    except UnknownTaskError as err:
        raise ConfigError(f"--task: {err}") from None
    preset = overrides.get("preset", TrainConfig.preset)
    values: dict = {}
    sources = []

    paper = preset_table("paper")
    family = spec.family if spec.family in paper else "default"
    if family != "default":
        values.update(_settings(paper["default"], "paper.toml [default]"))
    values.update(_settings(paper[family], f"paper.toml [{family}]"))
    sources.append(_source("paper", family, paper[family]))

    if preset == "best":
        best = preset_table("best")
        sections = {f"family.{spec.family}": best.get("family", {}).get(spec.family), spec.name: best.get(spec.name)}
        for name, section in sections.items():  # the family's recipe, then the task's own
            if section is not None:
                values.update(_settings(section, f"best.toml [{name}]"))
                sources.append(_source("best", name, section))
    elif preset != "paper":
        path = Path(preset)
        if path.suffix != ".toml":
            raise ConfigError(f"--preset must be one of {', '.join(BUILTIN_PRESETS)} or a .toml file, got {preset!r}")
        table = _read(path)
        sections = {name: value for name, value in table.items() if isinstance(value, dict)}
        own = None  # this task's section: (its settings, as written)
        for name, section in sections.items():  # every section, so a typo anywhere is reported now
            try:
                named = get_task(name)
            except UnknownTaskError:
                raise ConfigError(f"--preset: {path} has a section [{name}], which is not a registered task (a preset "
                                  "file holds settings at its top level, for every task, and in [<task>] sections; "
                                  "rlingua tasks lists the tasks)") from None
            settings = _settings(section, f"{path} [{name}]")
            if named is spec:
                own = (settings, section)
        top = {key: value for key, value in table.items() if key not in sections}
        values.update(_settings(top, str(path)))
        values.update(own[0] if own else {})
        sources.append(_source(str(path), spec.name if own else "", {**top, **(own[1] if own else {})}))

    values.update(overrides)
    values["task"] = task if ":" in task else spec.name  # "module:Task" keeps its module for resumes
    if values.get("controller") and not values.get("controller_sha256") and Path(values["controller"]).is_file():
        # Recorded in config.json: a resume or an eval of this run then refuses a file changed since.
        from ..controllers.loading import controller_file_sha256

        values["controller_sha256"] = controller_file_sha256(values["controller"])
    config = validate(TrainConfig(**values))
    return ResolvedConfig(config=config, preset=preset, sources=sources, overrides=dict(overrides))


def _resolve_resumed(overrides: dict) -> ResolvedConfig | None:
    """The saved config of the run being resumed, with the flags that may change applied; None if there is none."""
    from ..tasks import UnknownTaskError, get_task

    identity = {k: overrides[k] for k in ("task", "method", "seed") if k in overrides}
    run = Path(overrides.get("out") or f"runs/{TrainConfig(**identity).run_name}")
    if not (run / "config.json").exists():
        return None
    known = {f.name for f in dataclasses.fields(TrainConfig)}
    per_invocation = ("stop_after", "stop_at")  # where the last invocation was to stop, not where this one is
    on_disk = read_run_json(run / "config.json")
    meta = read_run_json(run / "run.json") if (run / "run.json").exists() else {}
    saved = {k: v for k, v in {**UNSAVED_BEFORE, **on_disk}.items() if k in known and k not in per_invocation}
    # The buffers' capacity is fixed by the checkpoint, not by a new --total-steps.
    capacity = replay_capacity(TrainConfig(**saved), meta)
    for name, value in overrides.items():
        if name in RESUME_MAY_CHANGE or name not in saved:
            continue
        given = value
        if name == "task" and ":" not in value:
            try:
                given = get_task(value).name
            except UnknownTaskError as err:
                raise ConfigError(f"--task: {err}") from None
        if _comparable(given) != _comparable(saved[name]):
            raise ConfigError(f"--resume: {flag(name)} {_shown(value)} differs from the run's own setting "
                              f"({_shown(saved[name])}) in {run}; a resumed run keeps its settings: drop the flag, "
                              f"or start a new run with another --out")
    config = validate(TrainConfig(**{**saved, **overrides}))
    return ResolvedConfig(config=config, preset=meta.get("preset", config.preset), sources=meta.get("sources", []),
                          overrides=dict(overrides), replay_capacity=capacity)


def _typed(overrides: dict) -> dict:
    """The overrides as their fields' types; ConfigError naming a key that is no setting or a bad value
    (the Python API's ``resolve({...})`` gets the CLI's one-line errors)."""
    names = {f.name for f in dataclasses.fields(TrainConfig)}
    out = {}
    for key, value in dict(overrides).items():
        if key not in names:
            raise ConfigError(f"{key!r} is not a setting (see rlingua train --help)")
        out[key] = convert(key, str(value) if isinstance(value, Path) else value)
    return out


def _comparable(value):
    return [_comparable(v) for v in value] if isinstance(value, (list, tuple)) else value


def _shown(value) -> str:
    return " ".join(map(str, value)) if isinstance(value, (list, tuple)) else str(value)
