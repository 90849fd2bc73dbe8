"""Validation and training curves of one or more runs as a PNG:

python train/plot_curves.py runs/bl-sarl runs/cd-sarl --out docs/img/sarl_curves.png
"""

from pathlib import Path

from socnav_mj.cli.common import script_parser
from socnav_mj.recording.curves import plot_runs

if __name__ == "__main__":
    p = script_parser(__doc__)
    p.add_argument("runs", nargs="+", type=Path)
    p.add_argument("--out", type=Path, required=True)
    args = p.parse_args()
    print(f"wrote {plot_runs(args.runs, args.out)}")
