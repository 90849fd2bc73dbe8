"""Same as the ``socnav-train`` console script, runnable from a checkout:

    python train/train.py --policy sarl --regime curriculum_diverse --out runs/cd-sarl

Regimes are data in ``socnav_mj/learning/regimes.py``; hyper-parameter defaults in
``socnav_mj/learning/run_config.py`` (TrainConfig), overridable with ``--set train.KEY=VALUE``.
"""

import sys

from socnav_mj.cli.train import main

if __name__ == "__main__":
    sys.exit(main())
