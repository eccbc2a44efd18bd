"""Benchmark results: experiments declared as files, their run folders, the report (``rlingua report``).

    benchmarks/experiments/<name>.toml                   an experiment (:mod:`.experiments`)
    benchmarks/results/<task>/<name>/<method>-s<seed>/   its runs (``rlingua train`` folders; :mod:`.runs`)
    benchmarks/results/summary.csv, INDEX.md             the report (:mod:`.report`)
    benchmarks/results/<task>/<name>.png, .md            per experiment and task

Modules: :mod:`.experiments` (the files, validated), :mod:`.runs` (run folders and per-run metrics),
:mod:`.report` (figures in the paper's style, tables, summary.csv, INDEX.md), :mod:`.sweep` (running an
experiment; ``benchmarks/sweep.py``), :mod:`.diagnostics` (helpers of the diagnostic scripts).
This layer may import :mod:`torchrl_rlingua.train` and below, never the CLI.
"""
from .experiments import Experiment, ExperimentError, find_experiment, load_experiment, load_experiments
from .runs import RunRecord, experiment_runs, run_metrics, stays_above, steps_to

__all__ = ["Experiment", "ExperimentError", "RunRecord", "experiment_runs", "find_experiment", "load_experiment",
           "load_experiments", "run_metrics", "stays_above", "steps_to"]
