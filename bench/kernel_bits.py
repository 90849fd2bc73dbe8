"""Do the float kernels decide a training's bits? The same imitation stage under other kernels.

    python bench/kernel_bits.py [--il-episodes 200] [--policy sarl]

Trains the imitation stage of one policy (``socnav-train --episodes 0``, seed 0) once per
kernel setting, each in its own process, and prints an MD5 of each run's ``il_model.pt``
weights beside the default's. ``MKL_CBWR=COMPATIBLE`` makes MKL use its portable code path,
``ATEN_CPU_CAPABILITY=default`` turns off torch's AVX2/AVX-512 kernels and
``NPY_DISABLE_CPU_FEATURES`` numpy's dispatched SIMD above its baseline: settings that
another CPU picks by itself. A setting whose weights differ from the default's shows that
a run's bits depend on the machine, not only on its config and seed (the clean re-run of
the shipped SARL cells, docs/results/clean/README.md). Every run is ~1 min on one core at
200 demonstrations.
"""

from __future__ import annotations

import hashlib
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from socnav_mj.cli.common import script_parser

VARIANTS = {
    "default": {},
    "MKL_CBWR=COMPATIBLE": {"MKL_CBWR": "COMPATIBLE"},
    "ATEN_CPU_CAPABILITY=default": {"ATEN_CPU_CAPABILITY": "default"},
    "NPY_DISABLE_CPU_FEATURES=X86_V3 X86_V4": {"NPY_DISABLE_CPU_FEATURES": "X86_V3 X86_V4"},
}
VARIANTS_KEYS = {k for v in VARIANTS.values() for k in v}  # unset unless a variant sets them


def weights_md5(path: Path) -> str:
    import torch

    state = torch.load(path, map_location="cpu", weights_only=True)["state_dict"]
    digest = hashlib.md5()
    for name, tensor in state.items():
        digest.update(name.encode())
        digest.update(np.ascontiguousarray(tensor.numpy()).tobytes())
    return digest.hexdigest()


def imitate(out: Path, policy: str, il_episodes: int, env_vars: dict[str, str]) -> str:
    env = {k: v for k, v in os.environ.items() if k not in VARIANTS_KEYS}
    env.update({"MUJOCO_GL": env.get("MUJOCO_GL", "egl"), **env_vars})
    cmd = [sys.executable, "-m", "socnav_mj.cli.train", "--policy", policy, "--out", str(out)]
    cmd += ["--episodes", "0", "--il-episodes", str(il_episodes), "--no-progress"]
    run = subprocess.run(cmd, env=env, capture_output=True, text=True)
    if run.returncode != 0:
        tail = (run.stderr.strip().splitlines() or ["(no output)"])[-1]
        raise SystemExit(f"error: socnav-train failed under {env_vars or 'default'}: {tail}")
    return weights_md5(out / "il_model.pt")


def main() -> int:
    ap = script_parser(__doc__)
    ap.add_argument("--policy", default="sarl", choices=("cadrl", "lstm_rl", "sarl"))
    ap.add_argument("--il-episodes", type=int, default=200)
    args = ap.parse_args()
    if args.il_episodes < 1:
        print("error: --il-episodes must be at least 1", file=sys.stderr)
        return 2
    what = f"MD5 of il_model.pt ({args.policy}, {args.il_episodes} demos)"
    print(f"| kernels | {what} | same as default |")
    print("|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        base = None
        for i, (name, env_vars) in enumerate(VARIANTS.items()):
            md5 = imitate(Path(tmp) / f"v{i}", args.policy, args.il_episodes, env_vars)
            base = base or md5
            print(f"| {name} | {md5} | {'yes' if md5 == base else 'NO'} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
