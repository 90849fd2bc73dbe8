"""The named environments (SPEC section 2's six plus the walled Corridor, Doorway and Room)
and the evaluation suites of section 7, as data."""

from __future__ import annotations

from typing import Any

from socnav_mj.config import EnvConfig, merge
from socnav_mj.errors import UnknownEnvError, suggest

ENVIRONMENTS: dict[str, dict[str, Any]] = {
    # name: (training/test use in the study) -> partial EnvConfig
    "SimpleCircle": {
        "time_limit": 25.0,
        "scenario": {"crossing": "circle", "n_humans": 5, "circle_radius": 4.0},
    },
    "SimpleSquare": {
        "time_limit": 25.0,
        "scenario": {
            "crossing": "square",
            "n_humans": 10,
            "square_width": 10.0,
            "circle_radius": 4.0,
        },
    },
    "LargeCircle": {
        "time_limit": 35.0,
        "scenario": {"crossing": "circle", "n_humans": 12, "circle_radius": 6.0},
    },
    "LargeSquare": {
        "time_limit": 35.0,
        "scenario": {
            "crossing": "square",
            "n_humans": 20,
            "square_width": 14.0,
            "circle_radius": 6.0,
        },
    },
    "DenseCircle": {
        "time_limit": 35.0,
        "scenario": {"crossing": "circle", "n_humans": 10, "circle_radius": 4.0},
    },
    "DenseSquare": {
        "time_limit": 35.0,
        "scenario": {
            "crossing": "square",
            "n_humans": 20,
            "square_width": 10.0,
            "circle_radius": 4.0,
        },
    },
}

# Beyond the study: goals 18 m away, farther than any training or Diverse-4 goal (at most
# 12 m), at the large environments' density (0.1 humans per m^2 of the circle or square)
# and about LargeCircle's time per metre of goal distance (35 s for 12 m).
ENVIRONMENTS.update(
    {
        "FarCircle": {
            "time_limit": 50.0,
            "scenario": {"crossing": "circle", "n_humans": 25, "circle_radius": 9.0},
        },
        "FarSquare": {
            "time_limit": 50.0,
            "scenario": {
                "crossing": "square",
                "n_humans": 40,
                "square_width": 20.0,
                "circle_radius": 9.0,
            },
        },
    }
)

# Beyond the study: the large environments' 12 m goals with a sparse crowd (2 humans). A
# model that weighs its few far-off humans more than the goal wanders here (issue 14).
ENVIRONMENTS.update(
    {
        f"Sparse{shape}": {
            **ENVIRONMENTS[f"Large{shape}"],
            "scenario": {**ENVIRONMENTS[f"Large{shape}"]["scenario"], "n_humans": 2},
        }
        for shape in ("Circle", "Square")
    }
)

# Scenes with walls and obstacles (socnav_mj/assets/scenes); the robot's start and goal
# come from the scene's robot_start / robot_goal sites where it has them.
ENVIRONMENTS.update(
    {
        "Corridor": {
            "time_limit": 30.0,
            "scene": "corridor.xml",
            "scenario": {
                "crossing": "flow",
                "n_humans": 8,
                "region_a": [-6.0, -4.0, -1.5, 1.5],
                "region_b": [4.0, 6.0, -1.5, 1.5],
            },
        },
        "Doorway": {
            "time_limit": 30.0,
            "scene": "doorway.xml",
            "scenario": {
                "crossing": "flow",
                "n_humans": 6,
                "region_a": [-4.6, -1.2, -2.6, 2.6],
                "region_b": [1.2, 4.6, -2.6, 2.6],
            },
        },
        "Room": {
            "time_limit": 30.0,
            "scene": "room.xml",
            "scenario": {"crossing": "circle", "n_humans": 6, "circle_radius": 3.6},
        },
    }
)

# suite -> list of (env name, human model)
SUITES: dict[str, list[tuple[str, str]]] = {
    "original": [("SimpleCircle", "orca")],
    "simple": [("SimpleCircle", "diverse"), ("SimpleSquare", "diverse")],
    "diverse-4": [
        ("LargeCircle", "diverse"),
        ("LargeSquare", "diverse"),
        ("DenseCircle", "diverse"),
        ("DenseSquare", "diverse"),
    ],
    # an extension: does a model head for goals farther than any it was shown?
    "far": [("FarCircle", "diverse"), ("FarSquare", "diverse")],
    # an extension: do far goals still win over a few distant humans?
    "sparse": [("SparseCircle", "diverse"), ("SparseSquare", "diverse")],
}


def env_config(name: str, updates: dict[str, Any] | None = None) -> EnvConfig:
    """Resolved, validated EnvConfig of a named environment with optional nested updates."""
    if name not in ENVIRONMENTS:
        raise UnknownEnvError(f"unknown environment {name!r}{suggest(name, ENVIRONMENTS)}")
    cfg = merge(EnvConfig(name=name), ENVIRONMENTS[name])
    if updates:
        cfg = merge(cfg, updates)
    return cfg.validate()


def suite(name: str) -> list[tuple[str, str]]:
    """(env name, human model) pairs of an evaluation suite."""
    if name not in SUITES:
        raise UnknownEnvError(f"unknown suite {name!r}{suggest(name, SUITES)}")
    return SUITES[name]
