"""Shared command-line plumbing: one-line errors, env-id parsing, shared options."""

from __future__ import annotations

import argparse
import functools
import math
import os
import sys
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, NoReturn

from socnav_mj.errors import ConfigError, SocNavError

if TYPE_CHECKING:
    from socnav_mj.evaluation import EvalTask

MODEL_HELP = (
    "a shipped model's name (e.g. cd-sarl), a run directory, a model .pt, or a CrowdNav "
    "rl_model.pth or output directory"
)
"""``--model``'s help: every form socnav_mj.policies.checkpoint.resolve_model_path takes."""


def _worth_showing(default: object) -> bool:
    """A default that --help should name: not None, False (a flag), [] or SUPPRESS (by
    identity and type: ``0 in (False,)`` is True, and 0 is worth showing)."""
    if default is None or default is False or default is argparse.SUPPRESS:
        return False
    return not (isinstance(default, list) and not default)


class DefaultsFormatter(argparse.HelpFormatter):
    """``--help`` with each option's default, where its help text does not say it."""

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        if "default" in text or not action.option_strings or not _worth_showing(action.default):
            return text
        default = action.default
        shown = " ".join(map(str, default)) if isinstance(default, list) else default
        return f"{text} (default: {shown})".lstrip()


class Parser(argparse.ArgumentParser):
    """argparse with the project's one-line errors: a bad option raises ConfigError, which
    ``one_line_errors`` prints as ``error: ...`` with status 2 (argparse would print the
    usage block first), and every option's default in ``--help``; subcommands' parsers
    are of this class too."""

    def __init__(self, *args: object, **kwargs: object) -> None:
        kwargs.setdefault("formatter_class", DefaultsFormatter)
        super().__init__(*args, **kwargs)

    def add_argument(self, *args: object, **kwargs: object) -> argparse.Action:
        if kwargs.get("help") is None and _worth_showing(kwargs.get("default")):
            kwargs["help"] = "(default: %(default)s)"  # argparse shows no line without help
        return super().add_argument(*args, **kwargs)

    def error(self, message: str) -> NoReturn:
        raise ConfigError(f"{message} (see {self.prog} --help)")


class ScriptParser(Parser):
    """Parser for the scripts under train/, eval/ and bench/, whose mains are not wrapped in
    ``one_line_errors``: a bad option prints one ``error:`` line and exits with 2."""

    def error(self, message: str) -> NoReturn:
        print(f"error: {message} (see {self.prog} --help)", file=sys.stderr)
        sys.exit(2)


def script_parser(doc: str | None) -> ScriptParser:
    """A script's parser, described by its docstring's first paragraph, whole."""
    first = (doc or "").strip().split("\n\n")[0]
    return ScriptParser(description=" ".join(first.split()))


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
        except BrokenPipeError:  # e.g. `socnav-sweep ... | head`: the reader left, quietly
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, sys.stdout.fileno())  # Python's own flush at exit fails no more
            raise SystemExit(141) from None

    return wrapper


def env_name_from_id(env: str) -> str:
    """Accept 'SimpleCircle', 'SimpleCircle-v0' or 'socnav_mj/SimpleCircle-v0'."""
    name = env.split("/", 1)[1] if env.startswith("socnav_mj/") else env
    if name.endswith("-v0"):
        name = name[: -len("-v0")]
    return name


def add_goal_horizon(p: argparse.ArgumentParser) -> None:
    """``--goal-horizon M`` for commands that run trained models."""
    p.add_argument(
        "--goal-horizon",
        type=positive_float,
        metavar="M",
        help="trained models see a waypoint at most M metres ahead on the way to the goal "
        "(our extension for goals farther than in training, e.g. 8; default: off, as CrowdNav)",
    )


SEED_LIMIT = 2**32
"""Seeds are below it: the range of numpy's legacy seeding (CrowdNav's ``np.random.seed``);
torch takes no seed of 2**64 or more, and a run derives further seeds from its own."""


def seed_arg(text: str) -> int:
    """argparse type for seeds: numpy and gymnasium take only integers >= 0, and a
    negative or huge one would fail inside a worker after the work began."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"invalid seed {text!r}: give an integer from 0 to 2**32 - 1"
        ) from None
    if not 0 <= value < SEED_LIMIT:
        raise argparse.ArgumentTypeError(
            f"invalid seed {value}: seeds are integers from 0 to 2**32 - 1"
        )
    return value


def check_episode_seeds(first: int, episodes: int, flag: str = "--seed") -> None:
    """Episode i plays seed ``first + i``: the last one must stay below ``SEED_LIMIT`` too."""
    last = first + episodes - 1
    if last >= SEED_LIMIT:
        raise ConfigError(
            f"{flag} {first} with {episodes} episodes reaches seed {last}: episode seeds go "
            "up to 2**32 - 1"
        )


def finite_float(text: str) -> float:
    """argparse type for a real number: NaN and infinities are refused here, before they
    reach a comparison that lets them through or a conversion that raises."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"invalid number {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"invalid number {text!r}: give a finite value")
    return value


def positive_float(text: str) -> float:
    """argparse type for a finite number > 0 (lengths, horizons, durations)."""
    value = finite_float(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f"invalid value {text!r}: give a number > 0")
    return value


def nonempty(text: str) -> str:
    """argparse type for names and paths: an empty one would silently mean a default (ORCA,
    no replay, the current folder) instead of what was meant."""
    if not text.strip():
        raise argparse.ArgumentTypeError("give a non-empty value")
    return text


def refuse_with_replay(args: argparse.Namespace, options: Sequence[str], verb: str) -> None:
    """A --replay's file fixes the episode: any of ``options`` (dests) given beside it would
    be ignored, so it is a one-line error instead (unset: None, or an empty list)."""
    if getattr(args, "replay", None) is None:
        return
    given = [f"--{k.replace('_', '-')}" for k in options if getattr(args, k) not in (None, [])]
    if given:
        raise ConfigError(f"--replay {verb} the recorded episode: {do_not_apply(given)}")


def do_not_apply(options: Sequence[str]) -> str:
    """``--a, --b do not apply`` (``does`` for one), for options a mode would ignore."""
    return f"{', '.join(options)} {'does' if len(options) == 1 else 'do'} not apply"


def check_kinematics(policies: list, task: EvalTask) -> EvalTask:
    """The task with the robot the policies drive; policies of another kinematics than the
    env's robot (``--set robot.kinematics=...``) are a one-line error before any episode."""
    kinds = {p.kinematics for p in policies}
    if len(kinds) > 1:
        have = ", ".join(f"{p.name} {p.kinematics}" for p in policies)
        raise ConfigError(f"the models drive robots of different kinematics ({have})")
    policy = policies[0]
    task = task.for_robot(policy.kinematics)
    robot = task.resolved_config().robot.kinematics
    if robot != policy.kinematics:
        raise ConfigError(
            f"policy {policy.name} drives a {policy.kinematics} robot, the env's robot is "
            f"{robot} (set robot.kinematics={policy.kinematics})"
        )
    return task
