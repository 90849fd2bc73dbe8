"""Time to render a 100-step episode at 640x480 to mp4 on one core (target <= 5 s).

Records a 100-step DenseSquare episode (20 humans, diverse; the robot waits
for the time limit), then replays it to an H.264 mp4 with all overlays. Prints
render and encode time separately and the ratio to the 5 s budget.

    MUJOCO_GL=egl python bench/bench_render.py [--size 640x480] [--rounds 3]
"""

from __future__ import annotations

import os
import statistics
import tempfile
import time

os.environ.setdefault("MUJOCO_GL", "egl")

from socnav_mj.cli.common import script_parser
from socnav_mj.env import SocNavEnv  # noqa: E402
from socnav_mj.recording import Recorder  # noqa: E402
from socnav_mj.recording import video as render  # noqa: E402
from socnav_mj.types import Kinematics  # noqa: E402


class Wait:
    name = "wait"
    needs_prediction = False
    kinematics = Kinematics.HOLONOMIC

    def reset(self) -> None:
        pass

    def set_obstacles(self, polygons) -> None:
        pass

    def act(self, obs, prediction=None):
        return [0.0, 0.0]

    def last_extras(self):
        return {}


def main() -> None:
    p = script_parser(__doc__)
    p.add_argument("--size", default="640x480")
    p.add_argument("--rounds", type=int, default=3)
    args = p.parse_args()
    w, h = render.parse_size(args.size)
    from socnav_mj.recording import run_episode

    traj = run_episode(
        Recorder(SocNavEnv("DenseSquare", human_model="diverse", time_limit=25.0)), Wait(), 1000
    )
    assert traj.n_steps == 100, traj.n_steps
    renders, encodes = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(args.rounds):
            t0 = time.perf_counter()
            frames = list(render.replay_frames(traj, width=w, height=h, title="bench"))
            t1 = time.perf_counter()
            render.write_video(frames, os.path.join(tmp, "v.mp4"))
            t2 = time.perf_counter()
            renders.append(t1 - t0)
            encodes.append(t2 - t1)
    r, e = statistics.median(renders), statistics.median(encodes)
    print(
        f"| {w}x{h}, {len(frames)} frames, 20 humans | render {r:.2f} s | encode {e:.2f} s | "
        f"total {r + e:.2f} s | budget 5 s | ratio {(r + e) / 5:.2f} |"
    )


if __name__ == "__main__":
    main()
