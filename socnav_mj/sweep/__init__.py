"""The study's ablation as one resumable job: train every policy x regime x seed, evaluate
each model on the suites, tabulate the results next to the study's Table 2.

``plan`` (trials, settings, paths) -> ``run`` (train through the library, evaluate) ->
``report`` (rows, tables, Figure 3) and ``export`` (shipping models, replay checks). A
finished model (model.pt) is never retrained, a checkpoint is resumed, an evaluation with
the same settings is never recomputed.
"""

from socnav_mj.learning.run_log import TIMING_PHASES
from socnav_mj.study import STUDY_TABLE2
from socnav_mj.sweep.export import export_models, outcome_string, replay_check
from socnav_mj.sweep.plan import (
    POLICIES,
    REGIMES,
    SUITES,
    Reference,
    Settings,
    Trial,
    eval_dir,
    eval_path,
    model_dir,
    reference_eval_path,
    shipped_trials,
    suites_for,
    trials,
)
from socnav_mj.sweep.report import (
    SittingClock,
    collect,
    collect_references,
    generalization_markdown,
    record_sitting,
    sittings_wall_s,
    table_markdown,
    timing_markdown,
    train_seconds,
    write_results,
)
from socnav_mj.sweep.run import (
    evaluate_reference,
    evaluate_trial,
    fork_plan,
    fork_ready,
    is_evaluated,
    progress,
    run_config,
    run_trial,
    train_trial,
)

__all__ = [
    "POLICIES",
    "REGIMES",
    "STUDY_TABLE2",
    "SUITES",
    "TIMING_PHASES",
    "Reference",
    "Settings",
    "Trial",
    "collect",
    "collect_references",
    "eval_dir",
    "eval_path",
    "evaluate_reference",
    "evaluate_trial",
    "export_models",
    "fork_plan",
    "fork_ready",
    "is_evaluated",
    "generalization_markdown",
    "model_dir",
    "outcome_string",
    "progress",
    "reference_eval_path",
    "SittingClock",
    "record_sitting",
    "replay_check",
    "run_config",
    "run_trial",
    "shipped_trials",
    "sittings_wall_s",
    "suites_for",
    "table_markdown",
    "timing_markdown",
    "train_seconds",
    "train_trial",
    "trials",
    "write_results",
]
