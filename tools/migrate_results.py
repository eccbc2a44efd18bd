"""Migrate the old result folders into declared experiments (re-runnable, idempotent; no reruns).

    python tools/migrate_results.py            # migrate what is left in the old layout, then check everything
    python tools/migrate_results.py --check    # only check the migrated runs (no moves, no writes)

Old layout: ``benchmarks/results*/<task>/<method><tag>-s<seed>/`` (15 folders, the old
``examples/train_rlingua.py`` runs and ``sweep.py``'s controller-alone runs). New layout:
``benchmarks/results/<task>/<experiment>/<method>-s<seed>/`` with one ``benchmarks/experiments/<name>.toml``
per old folder × tag (:data:`SPECS`). For every run it

1. moves the folder with ``git mv`` (if the destination already exists, e.g. the final files of a run
   copied again into its old folder, the old folder's files replace the destination's and the old
   folder is removed);
2. rewrites ``command.txt`` into the command that reproduces the run today,
   ``python -m torchrl_rlingua train --preset paper <the recorded flags> --out <new path>``, without
   ``--resume``; ``--stop-after`` becomes the step a stopped run reached (none for a finished run); the
   line that ran is kept in ``command.old.txt``;
3. checks that command: parsed with ``rlingua train``'s parser and resolved, every training-relevant
   field must equal the run's (old) ``config.json`` (:func:`check_run`; a field the old config does not
   have must be the value that reproduces the old script's behaviour, :data:`ABSENT_MEANS`); and that the
   experiment file declares the run with the same settings. Any mismatch stops the migration;
4. writes ``heldout.json`` for the held-out figures the README reports (:data:`HELDOUT`, measured
   with ``benchmarks/target_actor_eval.py --rounds 4 --episodes 50``), with their provenance.

It also moves ``results_free_success/free_success.md`` to ``benchmarks/results/`` and removes the old
per-folder ``results.md`` and figures (``rlingua report`` regenerates them per experiment).
"""
from __future__ import annotations

import argparse
import dataclasses
import functools
import json
import math
import re
import shlex
import shutil
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
OLD_RUN = re.compile(r"^(rlingua|td3|controller)(.*)-s(\d+)$")
METHOD_ORDER = ("rlingua", "td3", "controller")
#: Not training settings: where and how an invocation ran (``sample_ahead``: how many updates' rows one
#: buffer sample draws, the same distribution either way; the old runs drew one sample per update;
#: ``eval_target``: one more weight set evaluated, which the old runs did not have; ``keep_best``: a copy
#: of the weights kept for hand-over, which changes nothing in training).
IGNORED = ("out", "resume", "stop_after", "stop_at", "progress", "threads", "sample_ahead", "eval_target", "keep_best")
#: A field the old config.json does not have: the option did not exist yet, and this value is the old
#: script's behaviour (its networks were always SB3's 400-300, its logs always CSV, ...).
ABSENT_MEANS = {"method": "rlingua", "controller_variant": None, "controller_sha256": None, "p_min": 0.0, "warmup_steps": 0,
                "mix_episodes": False, "lambda_label": 0.0, "critic_uses_controller_data": False, "q_filter": False, "q_filter_below": 0.0,
                "normalize_q": False, "action_weights": None, "q_target_range": None, "obs_norm": False, "hidden": [400, 300],
                "actor_hidden": None, "precision": "fp32", "eval_average": None, "logger": "csv",
                "checkpoint_interval": 10_000, "imitate_successes": False, "schedule": "fixed",
                "trust_margin": 0.1, "trust_step": 1.0, "trust_floor": 0.0, "competence_episodes": 200, "device": "cpu", "buffers_on_device": False, "backend": "direct", "collectors": 1, "async_collection": False,
                "ray_address": None, "compile": False, "num_envs": 1, "vector_env": "serial",
                "residual_scale": 0.0, "residual_penalty": 0.0, "actor_learning_starts": 0, "label_failures": False}
#: Old config.json keys and the field each is today.
OLD_KEYS = {"no_controller": ("method", lambda v: "td3" if v else "rlingua"),
            "no_progress": ("progress", lambda v: not v)}
TRAIN = ["python", "-m", "torchrl_rlingua", "train"]

# -- what the old runs were, in the README's words ------------------------------------------------------

OLD_SCRIPT = ("Trained by the old examples/train_rlingua.py, whose defaults are today's --preset paper; each run's "
              "command.txt is the equivalent rlingua train command, checked field by field against its config.json "
              "(tools/migrate_results.py), and command.old.txt keeps the line that ran. That script's evals "
              "started at step eval_interval; today's trainer also evaluates at step 0, on an eval round of its "
              "own (the later rounds' episodes are unchanged).")
PRE_RELABEL = ("Predates the relabelling fix (64f6cbe): until then 80 % of the imitation batch on goal tasks carried "
               "a hindsight-relabelled goal with the controller's action for the original goal; today's code "
               "skips those rows, so the same command now trains the RLingua runs differently.")
UNSEEDED = ("Panda goals drawn unseeded (before e9e285d panda-gym reseeded its task from OS entropy on every reset "
            "without a seed): the same distribution, but not repeatable episode by episode.")
ONE_EVAL_STREAM = ("Evaluated before per-round eval seeds (f10b114): the evals drew one seeded episode stream, "
                   "which a --resume restarted; today eval round k has seed eval_round_seed(seed, k).")
OLD_CONTROLLER = ("The controller-alone runs predate per-round eval seeds (f10b114): they played the first 50 "
                  "(RLBench-like: 20) episodes of the eval env's seeded stream, where today's sweep plays "
                  "eval_round_seed(seed, 0).")


@dataclass
class Spec:
    """One experiment: the runs of old folder ``folder`` with method tag ``tag`` on ``tasks``."""

    name: str
    folder: str
    tag: str
    tasks: tuple
    label: str
    description: str
    finding: str = ""
    notes: tuple = ()
    controllers: bool = False  # takes the folder's controller-alone runs of its tasks
    compare: tuple = ()
    windows: tuple = ()
    thresholds: tuple = ()


RLB3 = ("open_drawer", "push_button", "put_item_in_container")
PANDA3 = ("PandaPickAndPlace", "PandaSlide", "PandaStack")
PUSH40K_BASE = ("push-40k:td3,controller",)
SLIDE_BASE = ("slide-200k-label5:controller", "slide-100k")
SLIDE_WINDOWS = ("2500-20000", "22500-40000", "42500-60000", "62500-80000", "82500-100000", "102500-120000",
                 "122500-140000", "142500-160000", "162500-180000", "182500-200000")
STACK_WINDOWS = ("5000-20000", "25000-40000", "45000-60000", "65000-80000", "85000-100000")
STACK_500K_WINDOWS = ("5000-20000", "45000-60000", "85000-100000", "125000-140000", "165000-180000", "205000-220000",
                      "245000-260000", "285000-300000", "325000-340000", "365000-380000", "405000-420000",
                      "445000-460000", "485000-500000")
SPECS = [
    # benchmarks/results: the first sweeps (2026-12-14)
    Spec("reach-6k", "results", "", ("PandaReach",), "paper settings",
         "RLingua, TD3+HER (--no-controller) and the controller alone on PandaReach, 6 000 env steps, eval every 250 "
         "steps over 50 episodes; the first benchmark sweep.",
         "RLingua reaches 0.8 eval success at 750 [500, 750] steps, TD3+HER at 2 500 [2 250, 4 750] (0.30×); both "
         "end at 1.00",
         (OLD_SCRIPT, PRE_RELABEL, UNSEEDED, ONE_EVAL_STREAM, OLD_CONTROLLER), controllers=True),
    Spec("push-20k", "results", "", ("PandaPush",), "paper settings",
         "RLingua, TD3+HER and the controller alone on PandaPush, 20 000 env steps, eval every 1 000 steps over 50 "
         "episodes; the first benchmark sweep.",
         "neither reaches 0.8 in 20 000 steps: medians over the seeds, RLingua final 0.46 (best 0.50), TD3+HER "
         "0.10 (best 0.16); the controller alone 1.00",
         (OLD_SCRIPT, PRE_RELABEL, UNSEEDED, ONE_EVAL_STREAM, OLD_CONTROLLER), controllers=True),
    Spec("push-20k-critic", "results", "+critic_ctrl", ("PandaPush",),
         "RLingua, critic also on R_LLM (--critic-uses-controller-data)",
         "Ablation of push-20k: the critics also train on the controller's transitions (the paper trains them on "
         "R_RL only); seed 0.", "final 0.62 at 20 000 steps against the paper loss's 0.46 (one seed)",
         (OLD_SCRIPT, PRE_RELABEL, UNSEEDED, ONE_EVAL_STREAM), compare=("push-20k",)),
    Spec("rlbench-5k", "results", "", RLB3, "paper settings (RLBench family)",
         "RLingua, TD3 (--no-controller) and the controller alone on three RLBench-like robosuite tasks, 5 000 env "
         "steps, eval every 500 steps over 20 episodes, 2 seeds.",
         "no method is near 0.8 at 5 000 steps: best eval RLingua 0.15 / 0.10 (open_drawer), 0.20 / 0.65 "
         "(push_button), 0.00 / 0.00 (put_item_in_container); TD3 0.60 / 0.00, 0.00 / 0.00, 0.00 / 0.00; the "
         "controllers 1.00",
         (OLD_SCRIPT, ONE_EVAL_STREAM, OLD_CONTROLLER), controllers=True),
    Spec("rlbench-5k-critic", "results", "+critic_ctrl", ("push_button",),
         "RLingua, critic also on R_LLM (--critic-uses-controller-data)",
         "Ablation on push_button at 5 000 steps: the critics also train on the controller's transitions; seed 1.",
         "worse: final 0.05", (OLD_SCRIPT, ONE_EVAL_STREAM), compare=("rlbench-5k",)),
    Spec("rlbench-15k", "results_15k", "", ("push_button",), "paper settings (RLBench family)",
         "RLingua and TD3 on push_button, 15 000 env steps, eval every 1 000 steps over 20 episodes, 2 seeds.",
         "RLingua passes 0.8 at 13 000 and 11 000 steps (best 0.90 / 0.95, final 0.80 / 0.40); TD3 alone best "
         "0.00 / 0.05", (OLD_SCRIPT, ONE_EVAL_STREAM)),
    Spec("rlbench-15k-qfilter", "results_15k", "-qfilter", ("push_button",),
         "RLingua + Q-filter on the imitation term (--q-filter)",
         "Ablation of rlbench-15k: imitate only where the critic prefers the controller's action (Nair et al. "
         "2018); 2 seeds.", "worse: best 0.45 / 0.00, final 0.30 / 0.00 (an untrained critic filters the imitation "
                            "signal away early)", (OLD_SCRIPT, ONE_EVAL_STREAM), compare=("rlbench-15k",)),
    Spec("rlbench-25k", "results_long", "", ("open_drawer", "put_item_in_container"),
         "paper settings (RLBench family)",
         "RLingua, TD3 and the controller alone on open_drawer and put_item_in_container, 25 000 env steps, eval "
         "every 1 250 steps over 20 episodes, 2 seeds.",
         "open_drawer: RLingua passes 0.8 at 10 000 and 21 250 steps (best 1.00 / 0.85, final 0.90 / 0.20), TD3 "
         "best 0.70 / 0.05; put_item_in_container: RLingua best 0.05 / 0.65 (still rising), TD3 0.00",
         (OLD_SCRIPT, ONE_EVAL_STREAM, OLD_CONTROLLER), controllers=True),
    # benchmarks/results_short: 10 000 steps on the harder panda tasks (2026-12-14)
    Spec("panda-10k", "results_short", "", PANDA3, "paper settings",
         "RLingua, TD3+HER and the controller alone on PickAndPlace, Slide and Stack, 10 000 env steps, eval every "
         "1 000 steps, 2 seeds; far below these tasks' 100 000-500 000-step targets.",
         "RLingua final (best), median of 2: PickAndPlace 0.33 (0.36), Slide 0.24 (0.32), Stack 0.03 (0.10); "
         "TD3+HER 0.05 (0.07), 0.01 (0.01), 0.00 (0.11)",
         (OLD_SCRIPT, PRE_RELABEL, UNSEEDED, ONE_EVAL_STREAM, OLD_CONTROLLER), controllers=True),
    # PickAndPlace
    Spec("pickandplace-100k", "results_pap100k", "", ("PandaPickAndPlace",), "paper settings",
         "RLingua (seeds 0, 1), TD3+HER and the controller alone (seeds 0-2) on PandaPickAndPlace, the issue's "
         "100 000-step budget, eval every 5 000 steps.",
         "RLingua ends at 0.64 / 0.58 (best 0.74 / 0.60), TD3+HER at 0.06 / 0.04 / 0.04 (best 0.12 / 0.14 / 0.16); "
         "the controller alone 1.00",
         (OLD_SCRIPT, PRE_RELABEL + " (RLingua seeds 0 and 1; TD3+HER seed 2 and the controller runs came "
                                    "after it, and λ_IM is 0 for TD3.)", UNSEEDED, ONE_EVAL_STREAM, OLD_CONTROLLER),
         controllers=True),
    Spec("pickandplace-100k-label1", "results_pap100k", "-label1", ("PandaPickAndPlace",),
         "RLingua + controller labels on the policy's steps (--lambda-label 1)",
         "With the relabelling fix, the controller also labels the policy's own steps and the actor imitates those "
         "labels with weight 1 (DAgger-style, not in the paper); seed 0 at 100 000 steps (seeds 1 and 2: "
         "pickandplace-50k-label1).",
         "0.9 eval success at 25 000 steps, final 1.00 at 100 000 (the issue's target: ≥ 0.9 by 100 000)",
         (OLD_SCRIPT, UNSEEDED, ONE_EVAL_STREAM), compare=("pickandplace-100k:td3,controller",)),
    Spec("pickandplace-50k-label1", "results_pap50k", "-label1", ("PandaPickAndPlace",),
         "RLingua + controller labels on the policy's steps (--lambda-label 1)",
         "Seeds 1 and 2 of pickandplace-100k-label1, at 50 000 steps.",
         "0.9 eval success at 10 000 and 25 000 steps, final 0.98 / 1.00 at 50 000",
         (OLD_SCRIPT, UNSEEDED, ONE_EVAL_STREAM),
         compare=("pickandplace-100k-label1", "pickandplace-100k:td3,controller")),
    # Push at 40 000
    Spec("push-40k", "results_push40k", "", ("PandaPush",), "paper settings",
         "RLingua, TD3+HER and the controller alone on PandaPush, 40 000 env steps, eval every 2 000 steps, 3 seeds.",
         "RLingua final 0.56 / 0.22 / 0.58 (median 0.56, 9× TD3+HER's), TD3+HER 0.06 / 0.06 / 0.08; the controller "
         "alone 1.00", (OLD_SCRIPT, PRE_RELABEL, UNSEEDED, ONE_EVAL_STREAM, OLD_CONTROLLER), controllers=True),
    Spec("push-40k-critic", "results_push40k", "+critic_ctrl", ("PandaPush",),
         "RLingua, critic also on R_LLM (--critic-uses-controller-data)",
         "Ablation of push-40k: the critics also train on the controller's transitions; seed 0.",
         "final 0.60, best 0.66 (paper loss: 0.56)", (OLD_SCRIPT, PRE_RELABEL, UNSEEDED, ONE_EVAL_STREAM),
         compare=("push-40k",)),
    Spec("push-40k-critic-pmin0.1", "results_push_ablation", "+critic_ctrl-pmin0.1", ("PandaPush",),
         "RLingua, --p-min 0.1, critic also on R_LLM",
         "Ablation of push-40k: p never decays below 0.1 and the critics also train on R_LLM; seed 0.",
         "final 0.60, best 0.72", (OLD_SCRIPT, PRE_RELABEL, UNSEEDED, ONE_EVAL_STREAM), compare=("push-40k",)),
    Spec("push-40k-im5", "results_push_ablation", "-im5", ("PandaPush",), "RLingua, --lambda-im 5",
         "Ablation of push-40k: imitation weight 5; seed 0 (its R_LLM is bc_probe.py's example).",
         "final 0.66", (OLD_SCRIPT, PRE_RELABEL, UNSEEDED, ONE_EVAL_STREAM), compare=("push-40k",)),
    Spec("push-40k-pmin0.1", "results_push_ablation", "-pmin0.1", ("PandaPush",),
         "RLingua, --p-min 0.1 (p never decays below 0.1)",
         "Ablation of push-40k: a floor of 0.1 on the controller's probability; 3 seeds.",
         "final 0.78 / 0.60 / 0.62 (median 0.62 against the paper loss's 0.56), best median 0.66",
         (OLD_SCRIPT, PRE_RELABEL, UNSEEDED, ONE_EVAL_STREAM), compare=("push-40k",)),
    Spec("push-40k-pmin0.1-utd2", "results_push_ablation", "-pmin0.1-utd2", ("PandaPush",),
         "RLingua, --p-min 0.1 --utd 2 (two updates per env step)",
         "Ablation of push-40k-pmin0.1: two gradient updates per env step; seed 0.", "final 0.62",
         (OLD_SCRIPT, PRE_RELABEL, UNSEEDED, ONE_EVAL_STREAM), compare=("push-40k",)),
    Spec("push-40k-v2", "results_push_v2", "", ("PandaPush",), "RLingua, paper loss with the relabelling fix",
         "push-40k's RLingua rerun after the relabelling fix (the imitation terms skip hindsight-relabelled rows); "
         "seed 0.", "final 0.68 against 0.56 before the fix", (OLD_SCRIPT, UNSEEDED, ONE_EVAL_STREAM),
         compare=PUSH40K_BASE),
    Spec("push-40k-label1", "results_push_v2", "-label1", ("PandaPush",),
         "RLingua + controller labels on the policy's steps (--lambda-label 1)",
         "With the relabelling fix, the actor also imitates the controller's labels on the policy's own steps, "
         "weight 1; 2 seeds.", "never 0.9 (best 0.84 / 0.88), final 0.76 / 0.86",
         (OLD_SCRIPT, UNSEEDED, ONE_EVAL_STREAM), compare=PUSH40K_BASE),
    Spec("push-40k-label5", "results_push_v2", "-label5", ("PandaPush",),
         "RLingua + controller labels on the policy's steps (--lambda-label 5)",
         "With the relabelling fix, the actor also imitates the controller's labels on the policy's own steps, "
         "weight 5 (DAgger-style, not in the paper); 3 seeds. Today's best preset for PandaPush.",
         "every seed reaches 0.9 within 40 000 steps: 28 000 [24 000, 34 000] (0.8 at 24 000 [24 000, 28 000]); "
         "final 0.90 / 0.88 / 0.84; TD3+HER stays below 0.16", (OLD_SCRIPT, UNSEEDED, ONE_EVAL_STREAM),
         compare=PUSH40K_BASE),
    # Reach after the fix
    Spec("reach-3k-v2", "results_reach_v2", "", ("PandaReach",), "RLingua, paper settings, with the relabelling fix",
         "reach-6k's RLingua rerun after the relabelling fix, 3 000 env steps, eval every 250 steps, 3 seeds "
         "(TD3+HER and the controller alone: reach-6k's).",
         "0.8 and 0.9 eval success at 500 [500, 500] steps: 0.20× TD3+HER's 2 500 (the paper: < 0.25×)",
         (OLD_SCRIPT, UNSEEDED, ONE_EVAL_STREAM), compare=("reach-6k:td3,controller",)),
    Spec("reach-3k-v2-label5", "results_reach_v2", "-label5", ("PandaReach",),
         "RLingua + controller labels on the policy's steps (--lambda-label 5)",
         "reach-3k-v2 with controller labels on the policy's steps, weight 5; 3 seeds.",
         "0.8 at 500 [250, 500] steps", (OLD_SCRIPT, UNSEEDED, ONE_EVAL_STREAM),
         compare=("reach-3k-v2", "reach-6k:td3,controller")),
    # RLBench-like, 50 000 steps (in progress when migrated)
    Spec("rlbench-50k-label5-avg-actor512", "results_rlbench", "-label5-avg-actor512", ("open_drawer", "push_button"),
         "RLingua + labels (--lambda-label 5), 512×3 actor, weight averaging (--eval-average 0.001)",
         "The recipe that holds PandaSlide at 0.8 (slide-200k-label5-avg-actor512) on two RLBench-like tasks, "
         "50 000 env steps, eval every 2 500 steps over 50 episodes; seed 0.",
         "in progress when migrated (re-run tools/migrate_results.py on their final files)",
         (OLD_SCRIPT, "Still running when migrated: the migrated state is the committed one (last checkpoint at "
                      "10 000 steps); run tools/migrate_results.py again on the final files."),
         compare=("rlbench-25k:controller", "rlbench-5k:controller")),
    # Slide
    Spec("slide-200k-label5", "results_slide", "-label5", ("PandaSlide",),
         "RLingua + labels (--lambda-label 5), 400-300 actor",
         "With the relabelling fix and controller labels (weight 5), --buffer-size 60000, eval every 2 500 steps, "
         "3 seeds, run to 100 000 and resumed to 140 000 and 200 000; the controller alone on 3 seeds.",
         "every seed's eval curve touches 0.8 (first at 110 000 / 117 500 / 120 000) but does not hold it: last "
         "five evals 0.76 / 0.68 / 0.70 at 200 000; held-out live / TD3-target 0.695 / 0.730, 0.635 / 0.745, "
         "0.560 / 0.755",
         (OLD_SCRIPT, "Run in stages: seed 0's first 50 000 steps under a 60 000-step budget, resumed from its "
                      "50 000 checkpoint with the 100 000 budget; seed 1 paused and resumed at 10 000; all three "
                      "then resumed to 140 000 and to 200 000 after removing summary.json. Every stage had "
                      "--buffer-size 60000 (hence that flag), so one command with the final budget trains the same "
                      "config.",
          UNSEEDED.replace("Panda goals", "Goals") + " (Seeds 0 and 1 before their resumes at 50 000 / 10 000; "
                                                     "seed 2 was seeded throughout.)",
          ONE_EVAL_STREAM + " (These runs were resumed, so their later evals replayed the first rounds' "
                            "episodes.)", OLD_CONTROLLER),
         controllers=True, compare=("slide-100k",), windows=SLIDE_WINDOWS),
    Spec("slide-100k", "results_slide", "", ("PandaSlide",), "TD3+HER (--no-controller), --buffer-size 60000",
         "The TD3+HER baseline of slide-200k-label5 at 100 000 steps; seed 0.", "0.00 at 100 000 (best 0.08)",
         (OLD_SCRIPT, ONE_EVAL_STREAM), compare=("slide-200k-label5:controller",)),
    Spec("slide-200k-label5-avg", "results_slide", "-label5-avg", ("PandaSlide",),
         "RLingua + labels (--lambda-label 5), weight averaging (--eval-average 0.001)",
         "slide-200k-label5 plus an exponential moving average of the actor's weights (rate 0.001), evaluated "
         "beside the live actor on the same episodes; seeds 0 and 1 to 200 000, seed 2 stopped at 120 000.",
         "the average holds 0.8 on seed 0 (mean eval 142 500-200 000: 0.83) but not on seed 1 (0.68); it wins 103 "
         "paired evals against the live actor and loses 47 (the rest ties); held-out live / target / averaged "
         "0.730 / 0.755 / 0.790 and "
         "0.755 / 0.770 / 0.760",
         (OLD_SCRIPT, "Seed 2 was stopped at 120 000 for time (resumable); its evals are its progress.json's, since "
                      "its scalars/ CSVs also held rows of an attempt killed at 47 500 and resumed from 40 000."),
         compare=SLIDE_BASE, windows=SLIDE_WINDOWS),
    Spec("slide-200k-label5-avg-actor512", "results_slide", "-label5-avg-actor512", ("PandaSlide",),
         "RLingua + labels (--lambda-label 5), 512×3 actor, weight averaging",
         "slide-200k-label5-avg with a three-layer 512-unit actor (--actor-hidden 512 512 512; the critics stay "
         "400-300); 3 seeds. Today's best preset for PandaSlide.",
         "first 0.8 at 37 500 / 47 500 / 52 500 (the 400-300 actor: 90 000 / 115 000 / 60 000); mean of the last "
         "five evals 0.84 / 0.81 / 0.82; held-out averaged actor 0.760 / 0.780 / 0.755 (live 0.790 / 0.695 / "
         "0.680)",
         (OLD_SCRIPT, "Stopped for time at 80 000 and at 90 000 (--stop-after) and resumed with the same command to "
                      "200 000."),
         compare=("slide-200k-label5-avg", "slide-200k-label5", "slide-100k"), windows=SLIDE_WINDOWS),
    Spec("slide-100k-label5-norm", "results_slide", "-label5-norm", ("PandaSlide",),
         "RLingua + labels (--lambda-label 5) + --obs-norm",
         "Ablation of slide-200k-label5: HER's running observation normaliser (--obs-norm); seed 0 to 100 000 "
         "(seeds 1 and 2: slide-60k-label5-norm).",
         "the rise is faster but seed 0 levels off at the baseline's height: mean eval 60 000-100 000 0.61 against "
         "0.60, final 0.60 against 0.74", (OLD_SCRIPT, ONE_EVAL_STREAM),
         compare=("slide-60k-label5-norm", "slide-200k-label5"), windows=SLIDE_WINDOWS[:5]),
    Spec("slide-60k-label5-norm", "results_slide", "-label5-norm", ("PandaSlide",),
         "RLingua + labels (--lambda-label 5) + --obs-norm",
         "Seeds 1 and 2 of slide-100k-label5-norm, budgets cut to 60 000 to fit the session.",
         "mean eval 25 000-50 000 0.49 / 0.49 (seed 0 0.56) against the baseline's 0.38 / 0.39 / 0.37",
         (OLD_SCRIPT, ONE_EVAL_STREAM), compare=("slide-100k-label5-norm", "slide-200k-label5"),
         windows=SLIDE_WINDOWS[:3]),
    Spec("slide-100k-label20", "results_slide", "-label20", ("PandaSlide",), "RLingua + labels, --lambda-label 20",
         "Ablation of slide-200k-label5: label weight 20; seed 0, stopped at 42 500 (its last checkpoint at "
         "40 000).", "mean eval over 25 000-42 500 steps 0.27 against λ_label 5's 0.37",
         (OLD_SCRIPT, "Stopped at 42 500; the committed evals end at its last checkpoint, 40 000 (the README's "
                      "figure to 42 500 was read from its scalars/ CSVs, which are not kept)."),
         compare=("slide-200k-label5",)),
    # Stack
    Spec("stack-100k-label5", "results_stack", "-label5", ("PandaStack",),
         "RLingua + labels (--lambda-label 5), 400-300 actor",
         "With the relabelling fix and controller labels (weight 5), 100 000 env steps, eval every 5 000; 2 seeds. "
         "The controller alone on 3 seeds (seed 2's added with stack-500k-warm50k-ep50-im50-actor512).",
         "at the do-nothing floor (0.034): final 0.04 / 0.02 (best 0.12 / 0.10); the policy has not learnt the first "
         "pick-and-place", (OLD_SCRIPT, "Seed 1 was paused and resumed at 10 000.",
                            UNSEEDED.replace("Panda goals", "Goals") + " (Seed 0 throughout, seed 1 before its "
                                                                       "resume.)", ONE_EVAL_STREAM,
                            OLD_CONTROLLER.replace("The controller-alone runs", "Controller seeds 0 and 1")),
         controllers=True, windows=STACK_WINDOWS),
    Spec("stack-100k-label5-norm", "results_stack", "-label5-norm", ("PandaStack",),
         "RLingua + labels (--lambda-label 5) + --obs-norm",
         "Ablation of stack-100k-label5: HER's running observation normaliser; seed 0.",
         "final 0.06, mean of the last five 0.06 (baseline 0.07): still at the floor",
         (OLD_SCRIPT, "Paused at 70 000 and resumed to 100 000.", ONE_EVAL_STREAM),
         compare=("stack-100k-label5",), windows=STACK_WINDOWS),
    Spec("stack-100k-label5-qnorm", "results_stack", "-label5-qnorm", ("PandaStack",),
         "RLingua + labels (--lambda-label 5) + --normalize-q",
         "Ablation of stack-100k-label5: the actor's −Q term divided by mean |Q|; seed 0, stopped at 30 000 to give "
         "the cores to Slide.", "label MSE stays at 0.16-0.20; eval success at the floor",
         (OLD_SCRIPT, ONE_EVAL_STREAM), compare=("stack-100k-label5",), windows=STACK_WINDOWS),
    Spec("stack-100k-label5-norm-qnorm", "results_stack", "-label5-norm-qnorm", ("PandaStack",),
         "RLingua + labels (--lambda-label 5) + --obs-norm --normalize-q",
         "Ablation of stack-100k-label5: both normalisations; seed 0, stopped at 40 000 to give the cores to Slide.",
         "label MSE 0.08-0.10; eval success at the floor", (OLD_SCRIPT, ONE_EVAL_STREAM),
         compare=("stack-100k-label5",), windows=STACK_WINDOWS),
    Spec("stack-500k-step50-im5-actor512", "results_stack", "-step50-im5-actor512", ("PandaStack",),
         "RLingua, per-step mixing at p 0.5, λ_IM 5, 512×3 actor",
         "The controller acts on half of the steps (--p-llm 0.5 --p-min 0.5), --lambda-im 5, a 512×3 actor, "
         "averaged (--eval-average 0.001); seed 0, stopped at 40 000.",
         "no better than the earlier runs to 40 000 steps (mean eval 0.08-0.09): the gain is whole episodes, not "
         "more controller steps", (OLD_SCRIPT,), compare=("stack-100k-label5",), windows=STACK_WINDOWS),
    Spec("stack-500k-ep50-im5-actor512", "results_stack", "-ep50-im5-actor512", ("PandaStack",),
         "RLingua, whole controller episodes (--mix-episodes, p 0.5), λ_IM 5, 512×3 actor",
         "The controller drives whole episodes with probability 0.5 (--mix-episodes --p-llm 0.5 --p-min 0.5), "
         "--lambda-im 5, a 512×3 actor, averaged; seed 0, stopped at 100 000 (--stop-after).",
         "lifts Stack off the floor: mean eval 85 000-100 000 0.22; held-out live / target / averaged "
         "0.100 / 0.195 / 0.215 at 100 000", (OLD_SCRIPT,), compare=("stack-100k-label5",), windows=STACK_WINDOWS),
    Spec("stack-500k-ep50-im5-critic-actor512", "results_stack", "-ep50-im5-critic-actor512", ("PandaStack",),
         "RLingua, whole controller episodes (p 0.5), λ_IM 5, 512×3 actor, critic also on R_LLM",
         "stack-500k-ep50-im5-actor512 with the critics also trained on R_LLM; seed 0, stopped at 40 000.",
         "mean eval 0.10 / 0.07 over 5 000-20 000 / 25 000-40 000, no better", (OLD_SCRIPT,),
         compare=("stack-500k-ep50-im5-actor512",), windows=STACK_WINDOWS),
    Spec("stack-500k-warm50k-ep50-im5-actor512", "results_stack", "-warm50k-ep50-im5-actor512", ("PandaStack",),
         "50 000 controller-only steps (--warmup-steps), then whole episodes at p 0.5, λ_IM 5, 512×3 actor",
         "stack-500k-ep50-im5-actor512 after a 50 000-step controller-only warm-up; seed 0, stopped at 100 000.",
         "mean eval 85 000-100 000 0.26; held-out live / target / averaged 0.220 / 0.240 / 0.265 at 100 000",
         (OLD_SCRIPT,), compare=("stack-100k-label5", "stack-500k-step50-im5-actor512", "stack-500k-ep50-im5-actor512",
                                 "stack-500k-ep50-im5-critic-actor512", "stack-500k-warm50k-ep50-im50-actor512"),
         windows=STACK_WINDOWS),
    Spec("stack-500k-warm50k-ep50-im50-actor512", "results_stack", "-warm50k-ep50-im50-actor512", ("PandaStack",),
         "50 000 controller-only steps, then whole episodes at p 0.5, λ_IM 50, 512×3 actor",
         "stack-500k-warm50k-ep50-im5-actor512 with --lambda-im 50, to the issue's 500 000-step budget; 3 seeds. "
         "Today's best preset for PandaStack.",
         "holds ~0.6: mean eval 400 000-500 000 0.60 / 0.62 / 0.62, first eval ≥ 0.6 at 230 000 / 125 000 / 140 000; "
         "held-out at 500 000 averaged 0.565 / 0.590 / 0.650 (live 0.500 / 0.485 / 0.380)",
         (OLD_SCRIPT, "Run in stages, stopped and resumed from checkpoints (seed 0 via 100 000 and 330 000; seed 1 "
                      "via 230 000, its last 100 000 steps alone with --threads 2; seed 2 alone with --threads 2, "
                      "stopped at 270 000 and 450 000); command.txt keeps each run's recorded --threads. Held-out "
                      "figures at those checkpoints are in heldout.json's \"earlier\"."),
         compare=("stack-100k-label5:controller", "stack-500k-warm50k-ep50-im5-actor512"),
         windows=STACK_500K_WINDOWS, thresholds=(0.6, 0.8)),
    # benchmarks/results_tradeoffs: what the faster configurations cost (2026-12-14)
    Spec("reach-3k", "results_tradeoffs", "", ("PandaReach",), "RLingua, fp32, 1 update per step",
         "The baseline of the speed trade-offs: RLingua on PandaReach, 3 000 env steps, eval every 250; 3 seeds.",
         "0.9 at 750 [500, 750] steps", (OLD_SCRIPT, PRE_RELABEL, UNSEEDED, ONE_EVAL_STREAM),
         compare=("reach-6k:td3,controller",)),
    Spec("reach-3k-bf16", "results_tradeoffs", "-bf16", ("PandaReach",), "RLingua, --precision bf16",
         "reach-3k with the hidden layers under bfloat16 autocast; 3 seeds.", "0.9 at 500 [500, 500] steps",
         (OLD_SCRIPT, PRE_RELABEL, UNSEEDED, ONE_EVAL_STREAM), compare=("reach-3k",)),
    Spec("reach-3k-utd0.5", "results_tradeoffs", "-utd0.5", ("PandaReach",), "RLingua, --utd 0.5",
         "reach-3k with half an update per env step; 3 seeds.", "0.9 at 750 [750, 1000] steps",
         (OLD_SCRIPT, PRE_RELABEL, UNSEEDED, ONE_EVAL_STREAM), compare=("reach-3k",)),
    Spec("reach-3k-batch128", "results_tradeoffs", "-batch128", ("PandaReach",), "RLingua, --batch-size 128",
         "reach-3k with batches of 128; 3 seeds.", "0.9 at 500 [500, 750] steps",
         (OLD_SCRIPT, PRE_RELABEL, UNSEEDED, ONE_EVAL_STREAM), compare=("reach-3k",)),
    Spec("reach-3k-utd0.5-batch128", "results_tradeoffs", "-utd0.5-batch128", ("PandaReach",),
         "RLingua, --utd 0.5 --batch-size 128",
         "reach-3k with half an update per env step and batches of 128 (1.66× SB3's speed on the AVX2 EPYC); "
         "3 seeds.", "0.9 at 750 [750, 750] steps: one eval interval behind",
         (OLD_SCRIPT, PRE_RELABEL, UNSEEDED, ONE_EVAL_STREAM), compare=("reach-3k",)),
    Spec("push-20k-bf16", "results_tradeoffs", "-bf16", ("PandaPush",), "RLingua, --precision bf16",
         "push-20k's RLingua with bfloat16 autocast; seed 0.", "best / final eval 0.54 / 0.46 (fp32: 0.50 / 0.46)",
         (OLD_SCRIPT, PRE_RELABEL, UNSEEDED, ONE_EVAL_STREAM), compare=("push-20k:rlingua",)),
    Spec("push-20k-bf16-utd0.5", "results_tradeoffs", "-bf16-utd0.5", ("PandaPush",),
         "RLingua, --precision bf16 --utd 0.5", "push-20k-bf16 with half an update per env step; seed 0.",
         "best / final 0.44 / 0.32: half the updates, slower", (OLD_SCRIPT, PRE_RELABEL, UNSEEDED, ONE_EVAL_STREAM),
         compare=("push-20k:rlingua",)),
    Spec("push-20k-utd0.5-batch128", "results_tradeoffs", "-utd0.5-batch128", ("PandaPush",),
         "RLingua, --utd 0.5 --batch-size 128", "push-20k's RLingua with --utd 0.5 --batch-size 128; seed 0.",
         "best / final 0.62 / 0.50: nothing measurable lost on one seed at 20 000 steps",
         (OLD_SCRIPT, PRE_RELABEL, UNSEEDED, ONE_EVAL_STREAM), compare=("push-20k:rlingua",)),
]

# -- held-out figures the README reports (benchmarks/target_actor_eval.py, 4 rounds x 50 episodes) -----


def _sets(live, target, average=None, episodes=200):
    out = {}
    for name, rate in (("live", live), ("target", target), ("average", average)):
        if rate is not None:
            out[name] = {"success": rate, "stderr": round(math.sqrt(rate * (1 - rate) / episodes), 4),
                         "episodes": episodes}
    return out


TAE = "measured with benchmarks/target_actor_eval.py --rounds 4 --episodes 50"
SLIDE_SOURCE = f"README.md, PandaSlide ('Part of the eval-to-eval swing is weight noise'), {TAE}"
AVG_SOURCE = f"README.md, PandaSlide ('Averaged actor', held-out test of the final checkpoints), {TAE}"
A512_SOURCE = f"README.md, PandaSlide ('A larger actor', held-out test of the 200 000-step checkpoints), {TAE}"
STACK100_SOURCE = f"README.md, PandaStack ('On 200 held-out episodes at 100 000'), {TAE}"
STACK500_SOURCE = f"README.md, PandaStack ('To 500 000, λ_IM 50 ...', held-out), {TAE} --threads 2"
#: (experiment, task, method, seed) -> heldout.json (final checkpoint; ``earlier``: earlier checkpoints).
HELDOUT = {
    **{("slide-200k-label5", "PandaSlide", "rlingua", s): {"step": 200000, "heldout": _sets(live, target),
                                                          "source": SLIDE_SOURCE}
       for s, live, target in ((0, 0.695, 0.730), (1, 0.635, 0.745), (2, 0.560, 0.755))},
    **{("slide-200k-label5-avg", "PandaSlide", "rlingua", s): {"step": 200000, "heldout": _sets(*v),
                                                              "source": AVG_SOURCE}
       for s, v in ((0, (0.730, 0.755, 0.790)), (1, (0.755, 0.770, 0.760)))},
    **{("slide-200k-label5-avg-actor512", "PandaSlide", "rlingua", s): {"step": 200000, "heldout": _sets(*v),
                                                                       "source": A512_SOURCE}
       for s, v in ((0, (0.790, 0.745, 0.760)), (1, (0.695, 0.810, 0.780)), (2, (0.680, 0.770, 0.755)))},
    ("stack-500k-ep50-im5-actor512", "PandaStack", "rlingua", 0):
        {"step": 100000, "heldout": _sets(0.100, 0.195, 0.215), "source": STACK100_SOURCE},
    ("stack-500k-warm50k-ep50-im5-actor512", "PandaStack", "rlingua", 0):
        {"step": 100000, "heldout": _sets(0.220, 0.240, 0.265), "source": STACK100_SOURCE},
    ("stack-500k-warm50k-ep50-im50-actor512", "PandaStack", "rlingua", 0):
        {"step": 500000, "heldout": _sets(0.500, 0.565, 0.565), "source": STACK500_SOURCE,
         "earlier": [{"step": 100000, "heldout": _sets(0.345, 0.385, 0.405), "source": STACK100_SOURCE},
                     {"step": 200000, "heldout": _sets(0.455, 0.485, 0.500), "source": STACK500_SOURCE},
                     {"step": 310000, "heldout": _sets(0.505, 0.545, 0.605), "source": STACK500_SOURCE},
                     {"step": 330000, "heldout": _sets(0.540, 0.600, 0.555), "source": STACK500_SOURCE}]},
    ("stack-500k-warm50k-ep50-im50-actor512", "PandaStack", "rlingua", 1):
        {"step": 500000, "heldout": _sets(0.485, 0.560, 0.590), "source": STACK500_SOURCE,
         "earlier": [{"step": 210000, "heldout": _sets(0.305, 0.470, 0.515), "source": STACK500_SOURCE},
                     {"step": 230000, "heldout": _sets(0.390, 0.495, 0.535), "source": STACK500_SOURCE}]},
    ("stack-500k-warm50k-ep50-im50-actor512", "PandaStack", "rlingua", 2):
        {"step": 500000, "heldout": _sets(0.380, 0.625, 0.650), "source": STACK500_SOURCE,
         "earlier": [{"step": 270000, "heldout": _sets(0.495, 0.620, 0.585), "source": STACK500_SOURCE},
                     {"step": 450000, "heldout": _sets(0.585, 0.640, 0.655), "source": STACK500_SOURCE}]},
}
FREE_SUCCESS_NOTE = ("\nMeasured before per-round eval seeds (f10b114), on the eval env's one seeded episode stream "
                     "(README); today's command evaluates the rounds eval_round_seed(seed, k).\n")


class MigrationError(RuntimeError):
    pass


# -- commands -------------------------------------------------------------------------------------------


def command_args(line: str) -> tuple[list[str], bool]:
    """The flags of a recorded command line, and whether it is the old script's."""
    tokens = shlex.split(line)
    for i, tok in enumerate(tokens):
        if tok.endswith("train_rlingua.py"):
            return tokens[i + 1:], True
        if tok == "train" and i > 0 and (tokens[i - 1].endswith("rlingua") or tokens[i - 1] == "torchrl_rlingua"):
            return tokens[i + 1:], False
    raise MigrationError(f"not a training command: {line!r}")


def without(args: list[str], flag: str, takes_value: bool) -> list[str]:
    out, skip = [], False
    for a in args:
        if skip:
            skip = False
            continue
        if a == flag:
            skip = takes_value
            continue
        if a.startswith(flag + "="):
            continue
        out.append(a)
    return out


def with_out(args: list[str], out: str) -> list[str]:
    args = list(args)
    if "--out" in args:
        args[args.index("--out") + 1] = out
    else:
        args += ["--out", out]
    return args


def new_command_lines(original: list[str], out: str, stopped_at: int | None) -> list[str]:
    """The lines of the migrated command.txt: the run today (see the module docstring)."""
    lines = [line for line in original if line.strip()]
    args, old_script = command_args(lines[0])
    if old_script:  # one line, the last invocation's: the run as one fresh invocation of today's trainer
        args = without(without(args, "--resume", False), "--stop-after", True)
        if "--preset" not in args:
            args = ["--preset", "paper", *args]  # the old script's defaults are today's paper preset
        if stopped_at is not None:
            args += ["--stop-after", str(stopped_at)]
        return [shlex.join(TRAIN + with_out(args, out))]
    out_lines = []
    for i, line in enumerate(lines):  # the trainer's own lines, one per invocation
        args, _ = command_args(line)
        if i == 0:
            args = without(args, "--resume", False)
        out_lines.append(shlex.join(TRAIN + with_out(args, out)))
    return out_lines


@functools.lru_cache(maxsize=None)
def _parser():
    from torchrl_rlingua.train.config import config_parser

    return config_parser()


def resolve_flags(args: list[str]):
    """The TrainConfig ``rlingua train <args>`` resolves to (its own parser and presets)."""
    from torchrl_rlingua.train import resolve
    from torchrl_rlingua.train.config import overrides_from_namespace

    return resolve(overrides_from_namespace(_parser().parse_args(args))).config


def resolve_line(line: str):
    """The TrainConfig a recorded ``rlingua train`` line resolves to."""
    return resolve_flags(command_args(line)[0])


def old_settings(config: dict) -> dict:
    """A run's config.json as TrainConfig fields (the old script's keys mapped)."""
    out = dict(config)
    for old, (new, fn) in OLD_KEYS.items():
        if old in out:
            out[new] = fn(out.pop(old))
    return out


def mismatches(cfg, config: dict) -> list[str]:
    """Training-relevant fields where ``cfg`` (a TrainConfig) differs from the run's config.json."""
    from torchrl_rlingua.train import TrainConfig

    old = old_settings(config)
    names = {f.name for f in dataclasses.fields(TrainConfig)}
    wrong = [f"{key}: config.json has {old[key]!r}, and rlingua train has no such setting"
             for key in old if key not in names]
    for f in dataclasses.fields(TrainConfig):
        if f.name in IGNORED or f.name == "preset":
            continue
        new = getattr(cfg, f.name)
        if f.name in old:
            want = old[f.name]
        elif f.name in ABSENT_MEANS:
            want = ABSENT_MEANS[f.name]
        else:
            wrong.append(f"{f.name}: the old config.json has no value and no old behaviour is known for it")
            continue
        if isinstance(want, tuple):
            want = list(want)
        if new != want and not (isinstance(new, float) and isinstance(want, (int, float)) and new == float(want)):
            wrong.append(f"{f.name}: command gives {new!r}, config.json has {want!r}")
    return wrong


def check_run(run: Path) -> list[str]:
    """Mismatches between a migrated run's command (line 1 of command.txt) and its config.json."""
    line = (run / "command.txt").read_text().splitlines()[0]
    return mismatches(resolve_line(line), json.loads((run / "config.json").read_text()))


# -- moving runs ------------------------------------------------------------------------------------------


def git(root: Path, *args: str) -> str:
    proc = subprocess.run(["git", "-C", str(root), *args], capture_output=True, text=True)
    if proc.returncode != 0:
        raise MigrationError(f"git {' '.join(args)}: {proc.stderr.strip()}")
    return proc.stdout


def old_runs(root: Path) -> list[tuple[str, str, Path]]:
    """``(folder, task, run_dir)`` of every run still in the old layout."""
    out = []
    for folder in sorted((root / "benchmarks").glob("results*")):
        if not folder.is_dir():
            continue
        for task_dir in sorted(p for p in folder.iterdir() if p.is_dir()):
            for run in sorted(p for p in task_dir.iterdir() if p.is_dir()):
                if OLD_RUN.match(run.name) and any((run / f).exists() for f in ("config.json", "eval.csv",
                                                                                   "progress.json")):
                    out.append((folder.name, task_dir.name, run))
    return out


def spec_of(folder: str, task: str, method: str, tag: str) -> Spec:
    for spec in SPECS:
        if spec.folder == folder and task in spec.tasks:
            if method == "controller" and spec.controllers:
                return spec
            if method != "controller" and spec.tag == tag:
                return spec
    raise MigrationError(f"benchmarks/{folder}/{task}/{method}{tag}-s*: no experiment for it in SPECS")


def slide_norm_split(spec: Spec, run: Path) -> Spec:
    """The --obs-norm Slide runs had two budgets: 100 000 (seed 0) and 60 000 (seeds 1, 2)."""
    if spec.tag != "-label5-norm" or spec.folder != "results_slide":
        return spec
    total = json.loads((run / "config.json").read_text())["total_steps"]
    name = "slide-100k-label5-norm" if total == 100000 else "slide-60k-label5-norm"
    return next(s for s in SPECS if s.name == name)


def destination(root: Path, folder: str, task: str, run: Path) -> tuple[Spec, str, int, Path]:
    method, tag, seed = OLD_RUN.match(run.name).groups()
    spec = spec_of(folder, task, method, tag if method != "controller" else "")
    spec = slide_norm_split(spec, run)
    return spec, method, int(seed), root / "benchmarks" / "results" / task / spec.name / f"{method}-s{seed}"


def move(root: Path, src: Path, dest: Path, use_git: bool) -> str:
    dest.parent.mkdir(parents=True, exist_ok=True)
    if not dest.exists():
        if use_git:
            git(root, "mv", str(src.relative_to(root)), str(dest.relative_to(root)))
        else:
            shutil.move(str(src), str(dest))
        return "moved"
    # The destination exists: the old folder holds newer files of the same run (copied again). They win.
    for path in sorted(src.rglob("*")):
        if path.is_file():
            target = dest / path.relative_to(src)
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(path, target)
    if use_git:
        git(root, "rm", "-r", "-q", "--cached", "--ignore-unmatch", str(src.relative_to(root)))
    shutil.rmtree(src)
    if use_git:
        git(root, "add", str(dest.relative_to(root)))
    return "updated from a newer copy"


def stopped_at(run: Path) -> int | None:
    """Env steps a run without summary.json reached (its last checkpoint's last eval), else None."""
    if (run / "summary.json").exists():
        return None
    evals = json.loads((run / "progress.json").read_text())["evals"] if (run / "progress.json").exists() else []
    return int(evals[-1]["step"]) if evals else None


def _lines(path: Path) -> list[str]:
    return [line for line in path.read_text().splitlines() if line.strip()] if path.exists() else []


def old_script_command(run: Path) -> bool:
    """Whether the run's command.txt is still the old script's line (not migrated yet)."""
    lines = _lines(run / "command.txt")
    return bool(lines) and command_args(lines[0])[1]


def migrate_command(root: Path, run: Path) -> bool:
    """Write command.txt from the old script's line (command.txt if not migrated yet, else command.old.txt,
    which keeps it): the same every time for the same run folder, so a run copied in again with a later
    state gets its command (``--stop-after``) updated. A command the trainer recorded itself is left alone.
    Returns whether a file changed."""
    if not (run / "config.json").exists():
        return False
    if old_script_command(run):
        original = _lines(run / "command.txt")
    elif _lines(run / "command.old.txt") and command_args(_lines(run / "command.old.txt")[0])[1]:
        original = _lines(run / "command.old.txt")
    else:
        return False
    lines = new_command_lines(original, str(run.relative_to(root)), stopped_at(run))
    changed = False
    for name, text in (("command.old.txt", original), ("command.txt", lines)):
        content = "\n".join(text) + "\n"
        if not (run / name).exists() or (run / name).read_text() != content:
            (run / name).write_text(content)
            changed = True
    return changed


def write_heldout(root: Path, key: tuple, run: Path) -> bool:
    entry = HELDOUT.get(key)
    path = run / "heldout.json"
    if entry is None:
        return False
    if path.exists() and "source" not in json.loads(path.read_text()):
        return False  # measured by rlingua eval: it wins
    data = {"run": str(run.relative_to(root)), **entry}
    text = json.dumps(data, indent=2, ensure_ascii=False) + "\n"
    if path.exists() and path.read_text() == text:
        return False
    path.write_text(text)
    return True


# -- experiment files ---------------------------------------------------------------------------------------


def toml_value(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, int):
        return str(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{_key(k)} = {toml_value(v)}" for k, v in value.items()) + "}"
    raise TypeError(value)


def _key(k: str) -> str:
    return k if re.match(r"^[A-Za-z0-9_-]+$", k) else json.dumps(k)


def _one_or_table(per: dict):
    values = set(map(json.dumps, per.values()))
    return next(iter(per.values())) if len(values) == 1 else per


def experiment_fields(spec: Spec, runs: list[tuple[str, str, int, Path]]) -> dict:
    """tasks, methods, seeds, budget, eval settings and overrides of a spec's runs (checked consistent)."""
    from torchrl_rlingua.results.experiments import NOT_OVERRIDES
    from torchrl_rlingua.train import resolve

    methods = [m for m in METHOD_ORDER if any(r[1] == m for r in runs)]
    seeds = {}
    for method in methods:
        per_task = {task: sorted(s for t, m, s, _ in runs if m == method and t == task) for task in spec.tasks}
        distinct = {tuple(v) for v in per_task.values()}
        if len(distinct) != 1 or not next(iter(distinct)):
            raise MigrationError(f"{spec.name}: {method} has different seeds per task: {per_task}")
        seeds[method] = list(next(iter(distinct)))
    budget, interval, episodes, overrides = {}, {}, {}, None
    for task, method, seed, run in runs:
        if method == "controller":
            continue
        cfg = resolve_line((run / "command.txt").read_text().splitlines()[0])
        for table, value in ((budget, cfg.total_steps), (interval, cfg.eval_interval), (episodes, cfg.eval_episodes)):
            if table.setdefault(task, value) != value:
                raise MigrationError(f"{spec.name}: {run} differs from the other {task} runs in budget or evals")
        base = resolve({"task": task, "preset": "paper"}).config
        diff = {f.name: getattr(cfg, f.name) for f in dataclasses.fields(cfg)
                if f.name not in NOT_OVERRIDES and getattr(cfg, f.name) != getattr(base, f.name)}
        if overrides is None:
            overrides = diff
        elif diff != overrides:
            raise MigrationError(f"{spec.name}: {run} has other settings than the experiment's first run: "
                                 f"{diff} against {overrides}")
    if not budget:  # controller runs only: nothing trains
        raise MigrationError(f"{spec.name}: no training runs")
    for task in spec.tasks:
        if task not in budget:
            raise MigrationError(f"{spec.name}: no training run on {task}")
    return {"tasks": list(spec.tasks), "methods": methods,
            "seeds": seeds[methods[0]] if len({json.dumps(v) for v in seeds.values()}) == 1 else seeds,
            "budget": _one_or_table(budget), "eval_interval": _one_or_table(interval),
            "eval_episodes": _one_or_table(episodes), "overrides": overrides or {}}


def history(root: Path, paths: list[str]) -> tuple[str, list[str]]:
    """Date of the first commit that recorded ``paths``, and the first and last commits (short hashes)."""
    try:
        out = git(root, "log", "--diff-filter=AM", "--format=%h %ad", "--date=short", "--", *paths).split("\n")
    except MigrationError:
        return "", []
    commits = [line.split() for line in out if line.strip()]
    if not commits:
        return "", []
    first, last = commits[-1], commits[0]
    return first[1], [first[0]] if first[0] == last[0] else [first[0], last[0]]


def experiment_text(spec: Spec, fields: dict, date: str, commits: list[str], migrated_from: list[str]) -> str:
    lines = [f"# {spec.name}: migrated from the old result folders by tools/migrate_results.py",
             f"label = {toml_value(spec.label)}", f"description = {toml_value(spec.description)}"]
    if spec.finding:
        lines.append(f"finding = {toml_value(spec.finding)}")
    lines += ['preset = "paper"']
    for key in ("tasks", "methods", "seeds", "budget", "eval_interval", "eval_episodes"):
        lines.append(f"{key} = {toml_value(fields[key])}")
    if date:
        lines.append(f"date = {toml_value(date)}")
    if commits:
        lines.append(f"recorded_at = {toml_value(commits)}")
    lines.append(f"migrated_from = {toml_value(migrated_from)}")
    if spec.notes:
        lines.append("notes = [")
        lines += [f"  {toml_value(n)}," for n in spec.notes]
        lines.append("]")
    if fields["overrides"]:
        lines += ["", "[overrides]"] + [f"{k} = {toml_value(v)}" for k, v in fields["overrides"].items()]
    report = {}
    if spec.compare:
        report["compare"] = list(spec.compare)
    if spec.windows:
        report["windows"] = list(spec.windows)
    if spec.thresholds:
        report["thresholds"] = list(spec.thresholds)
    if report:
        lines += ["", "[report]"] + [f"{k} = {toml_value(v)}" for k, v in report.items()]
    return "\n".join(lines) + "\n"


# -- the migration ------------------------------------------------------------------------------------------


def migrated_runs(root: Path) -> list[tuple[Spec, str, str, int, Path]]:
    """``(spec, task, method, seed, run_dir)`` of every run in the new layout that belongs to a spec."""
    out = []
    for spec in SPECS:
        for task in spec.tasks:
            folder = root / "benchmarks" / "results" / task / spec.name
            for run in sorted(folder.glob("*-s*")) if folder.is_dir() else []:
                m = re.match(r"^(rlingua|td3|controller)-s(\d+)$", run.name)
                if m and run.is_dir():
                    out.append((spec, task, m.group(1), int(m.group(2)), run))
    return out


def controller_command(experiment: str, task: str, seed: int) -> str:
    """How a controller-alone run is (re)made today (``torchrl_rlingua.results.sweep.sweep_command``)."""
    return shlex.join(["python", "benchmarks/sweep.py", experiment, "--tasks", task, "--seeds", str(seed),
                       "--methods", "controller"])


def check_experiment(root: Path, spec: Spec, runs: list) -> list[str]:
    """The experiment file declares exactly these runs, and its flags resolve to each run's settings."""
    from torchrl_rlingua.results.experiments import load_experiment

    path = root / "benchmarks" / "experiments" / f"{spec.name}.toml"
    exp = load_experiment(path, root)
    found = {(t, m, s) for _, t, m, s, _ in runs}
    # Tasks with no run yet were added to the experiment after its migration (still to be run).
    declared = {r for r in exp.runs() if r[0] in {t for t, _, _ in found}}
    problems = []
    if declared != found:
        problems.append(f"{path}: declares {sorted(declared - found)} not found, "
                        f"finds {sorted(found - set(exp.runs()))} not declared")
    for _, task, method, seed, run in runs:
        if method == "controller":
            continue
        wrong = mismatches(resolve_flags(exp.train_flags(task, method, seed)),
                           json.loads((run / "config.json").read_text()))
        problems += [f"{path} for {run.relative_to(root)}: {w}" for w in wrong]
    return problems


def absolute_paths(root: Path) -> list[str]:
    """Recorded commands (command.txt under benchmarks/results) holding an absolute path."""
    bad = []
    for path in sorted((root / "benchmarks" / "results").rglob("command.txt")):
        for line in path.read_text().splitlines():
            tokens = shlex.split(line)
            if any(t.startswith("/") or "/work/" in t for t in tokens):
                bad.append(f"{path.relative_to(root)}: {line}")
    return bad


def migrate(root: Path = ROOT, *, check_only: bool = False, use_git: bool = True,
            rewrite_experiments: bool = False, log=print) -> dict:
    root = Path(root).resolve()
    moved = 0
    if not check_only:
        pending = old_runs(root)
        problems = []
        for folder, task, run in pending:
            try:
                destination(root, folder, task, run)
            except MigrationError as err:
                problems.append(str(err))
        if problems:
            raise MigrationError("runs with no experiment:\n  " + "\n  ".join(sorted(set(problems))))
        for folder, task, run in pending:
            spec, method, seed, dest = destination(root, folder, task, run)
            how = move(root, run, dest, use_git)
            moved += 1
            log(f"{run.relative_to(root)} -> {dest.relative_to(root)} ({how})")
        tidy(root, use_git, log)

    runs = migrated_runs(root)
    problems, commands, heldouts = [], 0, 0
    for spec, task, method, seed, run in runs:
        if method == "controller":
            continue
        if not check_only and migrate_command(root, run):
            commands += 1
        if old_script_command(run):
            problems.append(f"{run.relative_to(root)}: command.txt is still the old script's (not migrated)")
            continue
        problems += [f"{run.relative_to(root)}: {w}" for w in check_run(run)]
    if problems:
        raise MigrationError("the migrated commands do not reproduce their runs' config.json:\n  "
                             + "\n  ".join(problems))
    if not check_only:
        for spec, task, method, seed, run in runs:
            heldouts += write_heldout(root, (spec.name, task, method, seed), run)
        for spec in SPECS:
            path = root / "benchmarks" / "experiments" / f"{spec.name}.toml"
            spec_runs = [(t, m, s, r) for sp, t, m, s, r in runs if sp is spec]
            if not spec_runs:
                raise MigrationError(f"{spec.name}: no runs")
            if path.exists() and not rewrite_experiments:
                continue
            fields = experiment_fields(spec, spec_runs)
            old_paths = sorted({f"benchmarks/{spec.folder}/{t}/{m}{spec.tag if m != 'controller' else ''}-s{s}"
                                for t, m, s, _ in spec_runs})
            date, commits = history(root, old_paths)
            sources = []
            for t in spec.tasks:
                for m in fields["methods"]:
                    seeds = sorted(s for t2, m2, s, _ in spec_runs if t2 == t and m2 == m)
                    shown = str(seeds[0]) if len(seeds) == 1 else "{" + ",".join(map(str, seeds)) + "}"
                    sources.append(f"benchmarks/{spec.folder}/{t}/{m}{spec.tag if m != 'controller' else ''}-s{shown}")
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(experiment_text(spec, fields, date, commits, sources))
            log(f"wrote {path.relative_to(root)}")
    if not check_only:
        for spec, task, method, seed, run in runs:
            if method == "controller" and not (run / "command.txt").exists():
                (run / "command.txt").write_text(controller_command(spec.name, task, seed) + "\n")
    for spec, task, method, seed, run in runs:
        command = run / "command.txt"
        if method == "controller" and (not command.exists()
                                       or command.read_text().strip() != controller_command(spec.name, task, seed)):
            problems.append(f"{run.relative_to(root)}: no command.txt naming the sweep that reruns it")
    for spec in SPECS:
        problems += check_experiment(root, spec, [r for r in runs if r[0] is spec])
    problems += [f"absolute path in {b}" for b in absolute_paths(root)]
    problems += [f"presets cite a missing result folder: {p}" for p in missing_preset_results(root)]
    if problems:
        raise MigrationError("after the migration:\n  " + "\n  ".join(problems))
    trained = sum(1 for r in runs if r[2] != "controller")
    log(f"{len(runs)} runs in {len(SPECS)} experiments ({trained} trained runs' commands checked against their "
        f"config.json: 0 mismatches); {moved} moved, {commands} commands rewritten, {heldouts} heldout.json written")
    return {"runs": len(runs), "trained": trained, "moved": moved, "commands": commands, "heldout": heldouts}


def tidy(root: Path, use_git: bool, log) -> None:
    """free_success.md into benchmarks/results/; the old folders' results.md and figures out; empty folders out."""
    bench = root / "benchmarks"
    free_old, free_new = bench / "results_free_success" / "free_success.md", bench / "results" / "free_success.md"
    if free_old.exists():
        if free_new.exists():
            free_new.unlink()
        if use_git:
            git(root, "mv", str(free_old.relative_to(root)), str(free_new.relative_to(root)))
        else:
            shutil.move(str(free_old), str(free_new))
        log(f"{free_old.relative_to(root)} -> {free_new.relative_to(root)}")
    if free_new.exists() and FREE_SUCCESS_NOTE.strip() not in free_new.read_text():
        free_new.write_text(free_new.read_text().rstrip("\n") + "\n" + FREE_SUCCESS_NOTE)
    stale = [p for folder in bench.glob("results*") if folder.is_dir()
             for p in [*folder.glob("results.md"), *folder.glob("*.png")]]
    for path in sorted(stale):
        if use_git and git(root, "ls-files", str(path.relative_to(root))).strip():
            git(root, "rm", "-q", str(path.relative_to(root)))
        else:
            path.unlink()
        log(f"removed {path.relative_to(root)} (rlingua report regenerates it per experiment)")
    for folder in sorted(bench.glob("results_*"), reverse=True):
        for sub in sorted((p for p in folder.rglob("*") if p.is_dir()), key=lambda p: -len(p.parts)):
            if not any(sub.iterdir()):
                sub.rmdir()
        if folder.is_dir() and not any(folder.iterdir()):
            folder.rmdir()
            log(f"removed the empty {folder.relative_to(root)}")


def missing_preset_results(root: Path) -> list[str]:
    import tomllib

    missing = []
    for preset in sorted((root / "torchrl_rlingua" / "train" / "presets").glob("*.toml")):
        for section in tomllib.loads(preset.read_text()).values():
            missing += [p for p in section.get("results", []) if not (root / p).is_dir()]
    return missing


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--root", default=str(ROOT), help="the repository (default: this checkout)")
    p.add_argument("--check", action="store_true", help="only check the migrated runs and experiment files")
    p.add_argument("--rewrite-experiments", action="store_true",
                   help="write the experiment files again even where they exist (they are kept by default)")
    p.add_argument("--no-git", action="store_true", help="move with the file system instead of git mv")
    args = p.parse_args(argv)
    sys.path.insert(0, str(Path(args.root).resolve()))
    try:
        migrate(Path(args.root), check_only=args.check, use_git=not args.no_git,
                rewrite_experiments=args.rewrite_experiments)
    except MigrationError as err:
        print(f"migrate_results.py: FAILED: {err}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
