"""One-line, actionable errors.

Every error a user can cause (a bad option, an impossible crowd, a NaN action,
a diverged simulation) is a ``SocNavError``; entry points catch it, print its
message on one line and exit with status 2 instead of showing a traceback.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable


class SocNavError(Exception):
    """Base class: the message alone must tell the user what to change."""


class ConfigError(SocNavError, ValueError):
    """An unknown key, a wrong type or an out-of-range value in a config."""


class UnknownEnvError(ConfigError):
    """An environment or suite name that is not registered."""


class ScenarioError(SocNavError, RuntimeError):
    """A scenario that cannot be placed (too many or too large humans)."""


class InvalidActionError(SocNavError, ValueError):
    """A robot action with the wrong shape or a non-finite value."""


class SimulationError(SocNavError, RuntimeError):
    """MuJoCo diverged or produced non-finite state."""


def suggest(name: str, valid: Iterable[str]) -> str:
    """Return ' (did you mean X?)' for the nearest valid name, or the list of valid names."""
    valid = sorted(valid)
    close = difflib.get_close_matches(name, valid, n=3, cutoff=0.5)
    if close:
        return f" (did you mean {' or '.join(repr(c) for c in close)}?)"
    return f" (valid: {', '.join(valid)})"
