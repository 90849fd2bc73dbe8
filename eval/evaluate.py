"""Same as the ``socnav-eval`` console script, runnable from a checkout:

    python eval/evaluate.py --policy orca --suite original --episodes 100

Suites are data in ``socnav_mj/presets.py`` (SUITES).
"""

import sys

from socnav_mj.cli.eval import main

if __name__ == "__main__":
    sys.exit(main())
