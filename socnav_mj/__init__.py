"""socnav_mj: a MuJoCo-based physical crowd simulator for social robot navigation.

Importing the package registers the environments ``socnav_mj/<Name>-v0``.
"""

from socnav_mj.registration import env_id, register_all

register_all()

__all__ = ["env_id"]
__version__ = "0.1.0"
