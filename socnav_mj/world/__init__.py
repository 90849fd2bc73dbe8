"""The MuJoCo world: model building (MjSpec), resolved ids, and the only MjData agent I/O."""

from socnav_mj.world.builder import World, build_world
from socnav_mj.world.handles import Handles
from socnav_mj.world.state import AgentState

__all__ = ["AgentState", "Handles", "World", "build_world"]
