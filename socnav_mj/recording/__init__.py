"""Recording episodes as trajectories (numpy), from which metrics, videos and figures come."""

from socnav_mj.recording.recorder import Recorder, run_episode
from socnav_mj.trajectory import Trajectory

__all__ = ["Recorder", "Trajectory", "run_episode"]
