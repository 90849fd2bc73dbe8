import os

os.environ.setdefault("MUJOCO_GL", "egl")  # headless rendering in tests; set before mujoco loads

import numpy as np  # noqa: E402
import pytest  # noqa: E402
import torch  # noqa: E402

from socnav_mj.scenarios import Scenario  # noqa: E402
from socnav_mj.types import HumanModel  # noqa: E402

torch.set_num_threads(1)  # tests also run subprocesses; no oversubscription on 2 cores


@pytest.fixture(autouse=True, scope="session")
def _sb3_logs_in_a_temporary_folder(tmp_path_factory):
    """Stable-Baselines3's default logger makes an empty /tmp/SB3-<date> folder for every
    ``learn``; the suite's go to one folder pytest cleans up."""
    os.environ["SB3_LOGDIR"] = str(tmp_path_factory.mktemp("sb3"))
    yield
    os.environ.pop("SB3_LOGDIR", None)


def pytest_report_header(config):
    """Print the versions this run tests (README's tested range is what passed here)."""
    from importlib.metadata import version

    names = ("mujoco", "gymnasium", "numpy", "numba", "torch", "pyrvo2-danieldugas")
    return "socnav_mj tested with: " + ", ".join(f"{n} {version(n)}" for n in names)


def make_scenario(
    human_starts,
    human_goals,
    *,
    radii=None,
    v_pref=None,
    models=None,
    robot_start=(0.0, -4.0),
    robot_goal=(0.0, 4.0),
) -> Scenario:
    """A hand-staged scenario for tests."""
    hs = np.asarray(human_starts, dtype=float).reshape(-1, 2)
    n = len(hs)
    return Scenario(
        robot_start=np.asarray(robot_start, dtype=float),
        robot_goal=np.asarray(robot_goal, dtype=float),
        robot_radius=0.3,
        robot_v_pref=1.0,
        human_starts=hs,
        human_goals=np.asarray(human_goals, dtype=float).reshape(-1, 2),
        human_radii=np.full(n, 0.3) if radii is None else np.asarray(radii, dtype=float),
        human_v_pref=np.full(n, 1.0) if v_pref is None else np.asarray(v_pref, dtype=float),
        human_models=(
            np.full(n, HumanModel.ORCA, dtype=np.int8)
            if models is None
            else np.asarray(models, dtype=np.int8)
        ),
    )


@pytest.fixture
def staged():
    return make_scenario
