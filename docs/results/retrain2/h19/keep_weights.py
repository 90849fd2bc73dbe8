"""Watch a run's checkpoint.pt and keep each checkpoint's weights as weights/ep{N}.pt
(model.pt format: kind, state_dict, meta from il_model.pt), so every checkpoint of a run
can be evaluated (H19: does the freeze swing between neighbouring checkpoints?)."""
import sys, time, os
from pathlib import Path
import torch
run = Path(sys.argv[1]); out = run / "weights"
while not (run / "config.json").exists():
    time.sleep(5)
out.mkdir(exist_ok=True)
last = None
while True:
    ck = run / "checkpoint.pt"
    try:
        m = ck.stat().st_mtime if ck.exists() else None
        if m is not None and m != last:
            time.sleep(2)
            c = torch.load(ck, weights_only=False, map_location="cpu")
            il = torch.load(run / "il_model.pt", weights_only=False, map_location="cpu")
            ep = c["episode"]
            dst = out / f"ep{ep}.pt"
            if not dst.exists():
                tmp = out / f".ep{ep}.tmp"
                torch.save({"kind": il["kind"], "state_dict": c["net"], "meta": il["meta"]}, tmp)
                os.replace(tmp, dst)
                print("kept", ep, flush=True)
            last = m
    except Exception as e:  # a checkpoint caught mid-write: try again next round
        print("retry:", e, flush=True)
    if (run / "model.pt").exists() and last is not None:
        break
    time.sleep(15)
