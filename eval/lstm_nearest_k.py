"""Diagnostic: an LSTM-RL model evaluated seeing only some humans (K nearest, or moving).

Why: LSTM-RL reads the humans one by one (farthest first); trained among 5 humans, it may
read a 20-human crowd out of its range and freeze there (docs/results/retrain2/README.md).
If so, hiding all but the nearest K would unfreeze it. ``--hide-standing S`` hides instead
every human the robot observes slower than S m/s, to tell whether the freeze is its answer to
people who stand (a robot that sees nobody gets the LSTM's empty state). Hidden humans are
masked in ``LSTMRL.forward`` (as padding is), so everything else (planner, env, seeds) is
``socnav-eval``'s; the first line is the model's own evaluation, episode for episode.

    python eval/lstm_nearest_k.py --model docs/results/retrain2/lstm-eps01/bl-lstm-rl \\
        --env DenseSquare --episodes 100 --k 5 10 --hide-standing 0.1
"""

from __future__ import annotations

import sys

import torch

from socnav_mj import evaluation
from socnav_mj.cli.common import script_parser
from socnav_mj.policies import networks
from socnav_mj.policies.factory import policy_factory
from socnav_mj.policies.features import COL
from socnav_mj.types import CrowdMix

_nearest: int | None = None
_min_speed: float | None = None
_forward = networks.LSTMRL.forward
HUMAN_VELOCITY = slice(COL["vx_h"], COL["vy_h"] + 1)  # the human's velocity in a feature row
DISTANCE = COL["da"]  # the robot-human distance, as the network's own sort reads it


def _forward_seen(
    self: networks.LSTMRL, x: torch.Tensor, mask: torch.Tensor, **kwargs: bool
) -> torch.Tensor:
    """LSTMRL.forward with every human beyond the ``_nearest`` closest, and every human
    slower than ``_min_speed``, masked out (its keyword options passed on)."""
    if _nearest is not None and mask.shape[1] > _nearest:
        dist = x[..., DISTANCE].masked_fill(~mask, float("inf"))
        kth = torch.sort(dist, dim=1).values[:, _nearest - 1 : _nearest]
        mask = mask & (dist <= kth)
    if _min_speed is not None:
        mask = mask & (torch.linalg.norm(x[..., HUMAN_VELOCITY], dim=-1) >= _min_speed)
    return _forward(self, x, mask, **kwargs)


def main(argv: list[str] | None = None) -> int:
    global _nearest, _min_speed
    p = script_parser(__doc__)
    p.add_argument("--model", required=True, help="an LSTM-RL model directory or .pt file")
    p.add_argument("--env", default="DenseSquare")
    p.add_argument("--human-model", default="diverse", choices=[m.value for m in CrowdMix])
    p.add_argument("--episodes", type=int, default=100)
    p.add_argument("--seed", type=int, default=1000)
    p.add_argument("--k", type=int, nargs="*", default=[5, 10], help="nearest humans seen")
    p.add_argument(
        "--hide-standing", type=float, metavar="S", help="also: hide humans slower than S m/s"
    )
    args = p.parse_args(argv)
    if any(k < 1 for k in args.k):
        p.error("--k values must be >= 1")
    if args.hide_standing is not None and not args.hide_standing >= 0:
        p.error("--hide-standing must be a speed >= 0")
    factory = policy_factory(None, args.model, None)
    if not isinstance(getattr(factory(), "net", None), networks.LSTMRL):
        p.error(f"{args.model} is not an LSTM-RL model")
    torch.set_num_threads(1)
    task = evaluation.EvalTask(args.env, args.human_model)
    variants: list[tuple[str, int | None, float | None]] = [("all humans", None, None)]
    variants += [(f"nearest {k}", k, None) for k in args.k]
    if args.hide_standing is not None:
        variants.append((f"moving >= {args.hide_standing:g} m/s", None, args.hide_standing))
    networks.LSTMRL.forward = _forward_seen  # in this process only: workers=1 below
    try:
        for seen, _nearest, _min_speed in variants:
            res = evaluation.evaluate(
                [task], factory, episodes=args.episodes, seed=args.seed, workers=1, progress=False
            )
            a = res["aggregate"]
            print(
                f"{task.label} {seen:>18}: success {a['success']:.3f} "
                f"collision {a['collision']:.3f} timeout {a['timeout']:.3f}",
                flush=True,
            )
    finally:
        networks.LSTMRL.forward = _forward
        _nearest = _min_speed = None
    return 0


if __name__ == "__main__":
    sys.exit(main())
