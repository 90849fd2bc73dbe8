"""Planner decisions and SGD minibatches against CrowdNav-style loops, side by side.

Planner: our batched lookahead (one forward of 81 x N rows, the env's crowd
prediction computed once) vs CrowdNav's way (for each of the 81 actions: query
the crowd models again, build that action's features, one forward of N rows).
SGD: our index sampling from preallocated tensors and foreach optimizer vs
CrowdNav's ``next(iter(DataLoader(memory, shuffle=True)))`` rebuilt for every batch
over a full 100k memory and a per-parameter SGD loop. Both run on one thread,
alternating blocks, median of rounds.

    python bench/bench_learning.py
"""

from __future__ import annotations

import statistics
import time

import numpy as np
import torch
from torch.utils.data import DataLoader, Dataset

from socnav_mj.cli.common import script_parser
from socnav_mj.env import SocNavEnv
from socnav_mj.learning.memory import ReplayMemory
from socnav_mj.learning.value_learning import ValueLearner
from socnav_mj.policies.features import rotate
from socnav_mj.policies.networks import make_network
from socnav_mj.policies.planner import Planner
from socnav_mj.robot import action_velocities


def states(name: str, n: int) -> list[tuple[dict, dict, SocNavEnv]]:
    env = SocNavEnv(name)
    out = []
    obs, _ = env.reset(seed=0)
    for k in range(n):
        out.append((obs, env.predict_humans()))
        obs, _, term, trunc, _ = env.step([0.0, 0.5])
        if term or trunc:
            obs, _ = env.reset(seed=k + 1)
    return out, env


def crowdnav_style_decision(net, obs, env: SocNavEnv) -> int:
    """81 separate crowd queries and batch-of-N forwards, features built per action."""
    robot = obs["robot"].astype(float)
    humans = obs["humans"][obs["humans_mask"] > 0.5].astype(float)
    best, best_v = 0, -np.inf
    for i, v in enumerate(action_velocities(float(robot[7]))):
        env.unwrapped._pending = None
        pred = env.predict_humans()  # CrowdNav re-simulates the env for every action
        nxt = humans.copy()
        nxt[:, 0:2] = pred["positions"][: len(humans)]
        nxt[:, 2:4] = pred["velocities"][: len(humans)]
        r = robot.copy()
        r[0:2] += v * 0.25
        r[2:4] = v
        x = rotate(
            torch.tensor(r, dtype=torch.float32)[None], torch.tensor(nxt, dtype=torch.float32)[None]
        )
        with torch.no_grad():
            val = float(net(x, torch.ones(1, len(humans), dtype=torch.bool)))
        if val > best_v:
            best, best_v = i, val
    return best


class _Mem(Dataset):
    def __init__(self, mem: ReplayMemory) -> None:
        self.mem = mem

    def __len__(self) -> int:
        return len(self.mem)

    def __getitem__(self, i):
        return self.mem.x[i], self.mem.mask[i], self.mem.y[i]


def main() -> None:
    p = script_parser(__doc__)
    p.add_argument("--decisions", type=int, default=200)
    p.add_argument("--batches", type=int, default=300)
    p.add_argument("--rounds", type=int, default=3)
    args = p.parse_args()
    torch.set_num_threads(1)
    print("| what | humans | ours (ms) | CrowdNav-style (ms) | speed-up |")
    print("|---|---|---|---|---|")
    for name, n in (("SimpleCircle", 5), ("DenseSquare", 20)):
        net = make_network("sarl").eval()
        planner = Planner(net)
        data, env = states(name, args.decisions)
        ours, theirs = [], []
        for _ in range(args.rounds):
            ts = []
            for obs, pred in data:
                t = time.perf_counter()
                planner.decide(obs, pred)
                ts.append(time.perf_counter() - t)
            ours.append(statistics.median(ts))
            ts = []
            env.reset(seed=0)
            for obs, _ in data[:20]:
                t = time.perf_counter()
                crowdnav_style_decision(net, obs, env)
                ts.append(time.perf_counter() - t)
            theirs.append(statistics.median(ts))
        o, c = statistics.median(ours) * 1e3, statistics.median(theirs) * 1e3
        print(f"| SARL decision (median) | {n} | {o:.2f} | {c:.1f} | {c / o:.0f}x |", flush=True)
    for kind, n in (("sarl", 5), ("sarl", 10), ("lstm_rl", 5), ("cadrl", 1)):
        torch.manual_seed(0)
        net = make_network(kind)
        mem = ReplayMemory(100000, n)
        mem.push(
            torch.randn(100000, n, 13), torch.ones(100000, n, dtype=torch.bool), torch.randn(100000)
        )
        learner = ValueLearner(net, 0.001, 0.9)
        # CrowdNav's learner: its own net copy, a per-parameter (non-foreach) SGD loop
        theirs_net = make_network(kind)
        theirs_net.load_state_dict(net.state_dict())
        theirs_opt = torch.optim.SGD(theirs_net.parameters(), 0.001, 0.9, foreach=False)

        def crowdnav_step(x, m, y, net=theirs_net, opt=theirs_opt):
            opt.zero_grad()
            torch.nn.functional.mse_loss(net(x, m), y).backward()
            opt.step()

        gen = torch.Generator().manual_seed(0)
        loader = DataLoader(_Mem(mem), batch_size=100, shuffle=True)
        ours, theirs = [], []
        for _ in range(args.rounds):
            t = time.perf_counter()
            learner.optimize(mem, args.batches, 100, gen)
            ours.append((time.perf_counter() - t) / args.batches)
            t = time.perf_counter()
            for _ in range(args.batches // 3):
                crowdnav_step(*next(iter(loader)))
            theirs.append((time.perf_counter() - t) / (args.batches // 3))
        o, c = statistics.median(ours) * 1e3, statistics.median(theirs) * 1e3
        print(
            f"| {kind} SGD minibatch of 100 | {n} | {o:.2f} | {c:.2f} | {c / o:.1f}x |", flush=True
        )


if __name__ == "__main__":
    main()
