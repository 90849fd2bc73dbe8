"""Crowd controllers: one immutable snapshot in, velocity setpoints for the whole crowd out."""

from socnav_mj.crowd.crowd import Crowd, CrowdSnapshot

__all__ = ["Crowd", "CrowdSnapshot"]
