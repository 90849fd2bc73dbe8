"""Shared command-line plumbing: one-line errors and env-id parsing."""

from __future__ import annotations

import functools
import sys
from collections.abc import Callable

from socnav_mj.errors import SocNavError


def one_line_errors(main: Callable[..., int | None]) -> Callable[..., int]:
    """Run ``main``; print a SocNavError as ``error: ...`` on stderr and exit with 2."""

    @functools.wraps(main)
    def wrapper(*args, **kwargs) -> int:
        try:
            return main(*args, **kwargs) or 0
        except SocNavError as exc:
            print(f"error: {exc}", file=sys.stderr)
            raise SystemExit(2) from None
        except KeyboardInterrupt:
            print("interrupted", file=sys.stderr)
            raise SystemExit(130) from None

    return wrapper


def env_name_from_id(env: str) -> str:
    """Accept 'SimpleCircle', 'SimpleCircle-v0' or 'socnav_mj/SimpleCircle-v0'."""
    name = env.split("/", 1)[1] if env.startswith("socnav_mj/") else env
    if name.endswith("-v0"):
        name = name[: -len("-v0")]
    return name
