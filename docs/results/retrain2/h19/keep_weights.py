"""Keep every checkpoint's weights of a running ``socnav-train`` run (H19).

``python keep_weights.py RUN_DIR`` (started beside ``socnav-train --out RUN_DIR``) watches
RUN_DIR/checkpoint.pt and, each time it is rewritten, saves its network weights as
RUN_DIR/weights/ep{N}.pt in the model.pt format (kind and meta from il_model.pt), so that
``socnav-eval --model RUN_DIR/weights/ep{N}.pt`` evaluates the run at every checkpoint.
It stops once the run has written model.pt.
"""

import sys
import time
from pathlib import Path

import torch

from socnav_mj.policies.checkpoint import save_torch_atomic

run = Path(sys.argv[1])
out = run / "weights"
while not (run / "config.json").exists():  # socnav-train refuses a directory made for it
    time.sleep(5)
out.mkdir(exist_ok=True)
last = None
while True:
    ck = run / "checkpoint.pt"
    try:
        mtime = ck.stat().st_mtime if ck.exists() else None
        if mtime is not None and mtime != last:
            time.sleep(2)
            c = torch.load(ck, weights_only=False, map_location="cpu")
            il = torch.load(run / "il_model.pt", weights_only=False, map_location="cpu")
            dst = out / f"ep{c['episode']}.pt"
            if not dst.exists():
                weights = {"kind": il["kind"], "state_dict": c["net"], "meta": il["meta"]}
                save_torch_atomic(weights, dst)
                print("kept", c["episode"], flush=True)
            last = mtime
    except Exception as exc:  # a checkpoint caught while it is replaced: next round
        print("retry:", exc, flush=True)
    if (run / "model.pt").exists() and last is not None:
        break
    time.sleep(15)
