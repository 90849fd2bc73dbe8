"""The goal-distance probe (socnav_mj.learning.probe) of finished models, one row each.

The trainer logs the probe during training (probe.csv); this measures it for any model
afterwards, e.g. the shipped ones (docs/generalization.md, H10):

    python train/probe_models.py bl-sarl cd-sarl bl-lstm-rl d-lstm-rl
"""

from __future__ import annotations

import sys

from socnav_mj.cli.common import one_line_errors, script_parser


@one_line_errors
def main(argv: list[str] | None = None) -> int:
    ap = script_parser(__doc__)
    ap.add_argument("models", nargs="+", help="model names, run directories or model files")
    args = ap.parse_args(argv)
    from socnav_mj.learning.probe import GoalDistanceProbe
    from socnav_mj.policies.value_policy import load_value_policy

    policies = [load_value_policy(m) for m in args.models]  # a bad model fails before work
    probe = GoalDistanceProbe.make()
    for name, policy in zip(args.models, policies, strict=True):
        row = probe.measure(policy.planner)
        cells = "  ".join(f"{k} {v:+.2f}" for k, v in row.items() if k.startswith("toward"))
        print(f"{name}: {cells}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
