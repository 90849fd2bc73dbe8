"""Closed sets shared by every layer: human models, layouts, outcomes, obstacle kinds and
the planner's human prediction."""

from __future__ import annotations

from enum import IntEnum, StrEnum


class HumanModel(IntEnum):
    """Which crowd model drives a human; stored per human as a small int array."""

    ORCA = 0
    SOCIAL_FORCE = 1


class CrowdMix(StrEnum):
    """The ``human_model`` option of an environment."""

    ORCA = "orca"
    SOCIAL_FORCE = "sf"
    DIVERSE = "diverse"


class Crossing(StrEnum):
    """Scenario layout (SPEC section 2)."""

    CIRCLE = "circle"
    SQUARE = "square"
    FLOW = "flow"


class Outcome(StrEnum):
    """How an episode ended; priority collision > success > timeout (SPEC section 4)."""

    SUCCESS = "success"
    COLLISION = "collision"
    TIMEOUT = "timeout"


class FarLayout(StrEnum):
    """How a far training episode (a far demonstration, or a far RL episode) is drawn from
    its stage's scenario, with a factor f from ``train.il_goal_scale``.

    ``endpoints``: the robot's start and goal move apart on their axis by f, the crowd is
    the stage's own draw (the crowd stays compact near the middle). ``scaled``: the whole
    scenario grows by f (circle radius, square side, the robot's ends), the same number of
    humans spread over it. ``scaled_sparse``: as ``scaled`` with 1 to n humans (uniform),
    so far goals also meet sparse crowds. ``mixed``: one of the three per episode (uniform,
    decided from the episode's seed), so far goals meet compact, spread and sparse crowds
    (docs/generalization.md, H10).
    """

    ENDPOINTS = "endpoints"
    SCALED = "scaled"
    SCALED_SPARSE = "scaled_sparse"
    MIXED = "mixed"


class StandingPlace(StrEnum):
    """Where a human who stands the whole episode (``scenario.standing_share``) stands.

    ``start``: at its own sampled start. ``path``: moved to a free point near the robot's
    straight line from start to goal (between a quarter and three quarters of the way,
    within ``scenarios.sampling.STANDING_PATH_HALF_WIDTH`` m of the line), so the robot
    must pass it, as it must pass the people who stand about a dense square
    (docs/generalization.md, H14-H15).
    """

    START = "start"
    PATH = "path"


class LidarFrame(StrEnum):
    """What the lidar's beam angles are measured from. ``world``: world +x (default).
    ``heading``: the robot's heading (``robot[8]``; a robot-mounted scanner, for the
    unicycle). ``goal``: the robot-to-goal direction, the x-axis of CrowdNav's robot-centric
    frame (what ``wrappers.RobotFrame`` needs)."""

    WORLD = "world"
    HEADING = "heading"
    GOAL = "goal"


class WallDistance(StrEnum):
    """Where Social Force's wall repulsion U0 exp(-d / R) measures d from. ``centre``: the
    agent's centre, as Helbing and Molnar define it (default). ``surface``: the agent's
    surface, radius-adjusted like the pedestrian term, our earlier form: exp(r / R), 4-7x
    stronger for radii of 0.3-0.4 m, which held Social Force humans in front of Doorway's
    1.2 m door (docs/differences.md)."""

    CENTRE = "centre"
    SURFACE = "surface"


class MemoryAtSwitch(StrEnum):
    """The replay memory at a curriculum switch. ``keep``: the first stage's samples stay and
    age out as new ones arrive (one process, our default). ``refill``: emptied and refilled
    by ``train.refill_episodes`` episodes of the new stage at the final epsilon before SGD
    goes on, as SNT's restarted second stage did (its train.py ``--resume``)."""

    KEEP = "keep"
    REFILL = "refill"


class CollisionTest(StrEnum):
    """What counts as a robot-human collision.

    ``contact``: a MuJoCo contact between the robot's and a human's geoms at any physics
    substep of the control step, or the two ending the step overlapping (the bodies
    touch; MuJoCo would list that contact at the next step's first substep).
    ``crowdnav``: CrowdNav's (and SNT's) test, made before the step: the robot moving at
    its new command and each human at the velocity it had at the step's start come within
    the sum of radii along the straight relative segment of one control step, even though
    the human then moves with its new velocity (docs/differences.md, "collision test").
    """

    CONTACT = "contact"
    CROWDNAV = "crowdnav"


class ObstacleKind(StrEnum):
    """The shape of a static obstacle (a scene's box or cylinder geom)."""

    BOX = "box"
    CYLINDER = "cylinder"


class Prediction(StrEnum):
    """How the planner predicts the humans' next states: the crowd models' own setpoints
    (CrowdNav's "query env") or constant velocity."""

    QUERY = "query"
    CONSTANT_VELOCITY = "constant_velocity"


class HumanOrder(StrEnum):
    """The order in which the planner's lookahead hands the next humans to an
    order-sensitive network (LSTM-RL). ``distance``: each state's humans far to near by
    that state's own distances, the order CrowdNav's LSTM-RL trains on (its memory holds
    sorted states) and ours, always. ``crowdnav``: CrowdNav's lookahead, which sorts
    only the current humans: with "query env" prediction the env's own order, at constant
    velocity the current state's far-to-near order (CrowdNav's ``lstm_rl.py`` /
    ``multi_human_rl.py``), what a CrowdNav-trained LSTM-RL was evaluated with."""

    DISTANCE = "distance"
    CROWDNAV = "crowdnav"


class Kinematics(StrEnum):
    """How the robot moves: holonomic (any velocity up to v_pref; actions are world-frame
    (vx, vy)) or unicycle (actions (v, omega): turn, then move along the new heading)."""

    HOLONOMIC = "holonomic"
    UNICYCLE = "unicycle"
