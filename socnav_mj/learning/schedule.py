"""Exploration schedule: epsilon from 0.5 to 0.1 linearly over 4000 episodes, then constant."""

from __future__ import annotations


def epsilon(episode: int, start: float, end: float, decay_episodes: int) -> float:
    if decay_episodes <= 0 or episode >= decay_episodes:
        return end
    return start + (end - start) * episode / decay_episodes
