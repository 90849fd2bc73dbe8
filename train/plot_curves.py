"""Validation and training curves of one or more runs as a PNG:

python train/plot_curves.py runs/bl-sarl runs/cd-sarl --out docs/img/sarl_curves.png
"""

import argparse
from pathlib import Path

from socnav_mj.recording.curves import plot_runs

if __name__ == "__main__":
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("runs", nargs="+", type=Path)
    p.add_argument("--out", type=Path, required=True)
    args = p.parse_args()
    print(f"wrote {plot_runs(args.runs, args.out)}")
