"""The architecture holds: lower layers never pull in torch, matplotlib or set MUJOCO_GL."""

import os
import subprocess
import sys

import pytest

LAYERS = [
    "socnav_mj",
    "socnav_mj.scenarios",
    "socnav_mj.crowd",
    "socnav_mj.events",
    "socnav_mj.reward",
    "socnav_mj.metrics",
    "socnav_mj.world",
    "socnav_mj.sim",
    "socnav_mj.env",
    "socnav_mj.recording",
    "socnav_mj.evaluation",
    "socnav_mj.policies.orca_robot",
    "socnav_mj.cli.eval",
    "socnav_mj.cli.train",
    "socnav_mj.cli.render",
    "socnav_mj.cli.scene",
    "socnav_mj.cli.figure",
    "socnav_mj.world.scene",
    "socnav_mj.recording.figures",
    "socnav_mj.rollout",
    "socnav_mj.trajectory",
    "socnav_mj.world.render",
    "socnav_mj.recording.video",
    "socnav_mj.study",
    "socnav_mj.sweep",
    "socnav_mj.cli.sweep",
    "socnav_mj.policies.factory",
]


@pytest.mark.parametrize("module", LAYERS)
def test_layer_imports_stay_light(module):
    code = (
        f"import os, sys; import {module}; "
        "bad = [m for m in ('torch', 'matplotlib') if m in sys.modules]; "
        "assert not bad, bad; assert 'MUJOCO_GL' not in os.environ"
    )
    env = {k: v for k, v in os.environ.items() if k != "MUJOCO_GL"}
    subprocess.run([sys.executable, "-c", code], check=True, env=env)


def test_numpy_only_layers_do_not_import_mujoco():
    code = (
        "import sys; import socnav_mj.scenarios, socnav_mj.crowd.social_force, "
        "socnav_mj.events, socnav_mj.reward, socnav_mj.metrics, socnav_mj.obstacles, "
        "socnav_mj.robot; "
        "assert 'mujoco' not in sys.modules, 'mujoco imported'"
    )
    # the package __init__ registers envs (gymnasium only, lazy entry points)
    subprocess.run([sys.executable, "-c", code], check=True)
