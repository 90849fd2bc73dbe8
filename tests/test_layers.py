"""The architecture holds: lower layers never pull in torch, matplotlib or set MUJOCO_GL, and
every import in the package (inside functions too) runs down the layers, without cycles."""

import ast
import os
import shutil
import subprocess
import sys
from pathlib import Path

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
    "socnav_mj.world.rays",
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


# --- the import graph, read from the source (imports inside functions included) --------

PACKAGE = Path(__file__).resolve().parents[1] / "socnav_mj"

# DESIGN.md's layer order, lowest first: a module may import its own layer or lower ones.
LAYER_ORDER = [
    ["socnav_mj.errors", "socnav_mj.types", "socnav_mj.files", "socnav_mj.study",
     "socnav_mj.foreign", "socnav_mj.jit"],
    ["socnav_mj.config", "socnav_mj.robot", "socnav_mj.obstacles"],
    ["socnav_mj.presets", "socnav_mj.registration", "socnav_mj"],
    ["socnav_mj.scenarios"],
    ["socnav_mj.world"],
    ["socnav_mj.crowd"],
    ["socnav_mj.sim", "socnav_mj.events", "socnav_mj.reward", "socnav_mj.observation",
     "socnav_mj.social_metrics",
     "socnav_mj.sensing", "socnav_mj.trajectory", "socnav_mj.metrics"],
    ["socnav_mj.env_setup", "socnav_mj.env", "socnav_mj.vector"],
    ["socnav_mj.rollout"],
    ["socnav_mj.recording", "socnav_mj.evaluation"],
    ["socnav_mj.policies", "socnav_mj.wrappers"],
    ["socnav_mj.learning"],
    ["socnav_mj.sweep"],
    ["socnav_mj.cli"],
]  # fmt: skip


def module_name(path: Path, root: Path) -> str:
    parts = list(path.relative_to(root.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def import_edges(root: Path) -> dict[str, set[str]]:
    """module -> the package modules it imports anywhere in its source. ``from pkg import
    name`` counts as importing ``pkg.name`` when that is a module, else ``pkg``."""
    files = {module_name(p, root): p for p in sorted(root.rglob("*.py"))}
    edges: dict[str, set[str]] = {}
    for mod, path in files.items():
        package = mod if path.name == "__init__.py" else mod.rpartition(".")[0]
        found: set[str] = set()
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Import):
                found |= {a.name for a in node.names}
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    base = package.split(".")[: len(package.split(".")) - node.level + 1]
                    source = ".".join(base + ([node.module] if node.module else []))
                else:
                    source = node.module or ""
                for a in node.names:
                    sub = f"{source}.{a.name}"
                    found.add(sub if sub in files else source)
        edges[mod] = {m for m in found if m in files and m != mod}
    return edges


def layer_of(mod: str) -> int:
    best, layer = -1, None
    for i, prefixes in enumerate(LAYER_ORDER):
        for p in prefixes:
            if (mod == p or mod.startswith(p + ".")) and len(p) > best:
                best, layer = len(p), i
    assert layer is not None, f"{mod} is in no layer of LAYER_ORDER: add it"
    return layer


def back_up_imports(edges: dict[str, set[str]]) -> list[str]:
    return sorted(
        f"{a} imports {b}" for a, deps in edges.items() for b in deps if layer_of(b) > layer_of(a)
    )


def cycles(edges: dict[str, set[str]]) -> list[list[str]]:
    """Import cycles, one path each (depth-first search)."""
    found, state = [], {}

    def visit(m: str, path: list[str]) -> None:
        state[m] = 1
        for d in sorted(edges.get(m, ())):
            if state.get(d) == 1:
                found.append(path[path.index(d) :] + [d] if d in path else [m, d])
            elif d not in state:
                visit(d, path + [d])
        state[m] = 2

    for m in sorted(edges):
        if m not in state:
            visit(m, [m])
    return found


def test_every_import_runs_down_the_layers_without_cycles():
    edges = import_edges(PACKAGE)
    assert len(edges) > 60 and sum(map(len, edges.values())) > 150  # it read the package
    assert back_up_imports(edges) == []
    assert cycles(edges) == []


def test_the_layer_check_catches_a_planted_back_up_import_and_cycle(tmp_path):
    planted = tmp_path / "socnav_mj"
    shutil.copytree(PACKAGE, planted, ignore=shutil.ignore_patterns("__pycache__"))
    with (planted / "metrics.py").open("a") as f:
        f.write("\n\ndef _planted():\n    from socnav_mj.policies import planner  # noqa\n")
    with (planted / "events.py").open("a") as f:
        f.write("\n\ndef _planted():\n    from socnav_mj import sim  # noqa\n")
    with (planted / "sim.py").open("a") as f:
        f.write("\nfrom socnav_mj.events import *  # noqa\n")
    edges = import_edges(planted)
    assert back_up_imports(edges) == ["socnav_mj.metrics imports socnav_mj.policies.planner"]
    assert any(set(c) == {"socnav_mj.events", "socnav_mj.sim"} for c in cycles(edges))
