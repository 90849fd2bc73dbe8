"""Validation and training curves of one or more runs as a PNG:

python train/plot_curves.py runs/bl-sarl runs/cd-sarl --out docs/img/sarl_curves.png
"""

import sys
from pathlib import Path

from socnav_mj.cli.common import one_line_errors, script_parser
from socnav_mj.files import check_writable_file
from socnav_mj.recording.curves import plot_runs


@one_line_errors
def main(argv: list[str] | None = None) -> int:
    p = script_parser(__doc__)
    p.add_argument("runs", nargs="+", type=Path)
    p.add_argument("--out", type=Path, required=True)
    args = p.parse_args(argv)
    check_writable_file(args.out, "--out", (".png", ".pdf", ".svg"))
    print(f"wrote {plot_runs(args.runs, args.out)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
