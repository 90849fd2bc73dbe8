"""Robot-frame observations and actions, Stable-Baselines3, and gymnasium's vector envs."""

import functools
import math

import gymnasium as gym
import numpy as np
import pytest
from conftest import make_scenario

import socnav_mj
from socnav_mj.env import SocNavEnv
from socnav_mj.errors import ConfigError
from socnav_mj.policies.checkpoint import CheckpointError
from socnav_mj.wrappers import RobotFrame


def staged(env, humans, **kw):
    scenario = make_scenario(humans, humans, **kw)
    return env.reset(seed=0, options={"scenario": scenario})


def test_features_are_crowdnavs_joint_state_in_the_goal_frame_by_hand():
    env = RobotFrame(SocNavEnv("SimpleCircle", n_humans=3))
    # robot (0, -4) -> goal (0, 4): the frame's x-axis is world +y, its y-axis world -x
    obs, _ = staged(env, [(1.0, -4.0), (0.0, 0.0)], radii=[0.4, 0.3])
    humans = obs["humans"].reshape(3, 7)
    np.testing.assert_allclose(obs["robot"], [8.0, 1.0, 0.0, 0.3, 0.0, 0.0], atol=1e-6)
    # human 0 at world (1, -4): 1 m to the robot's right -> (0, -1) in the robot frame
    np.testing.assert_allclose(humans[0], [0, -1, 0, 0, 0.4, 1.0, 0.7], atol=1e-6)
    np.testing.assert_allclose(humans[1], [4, 0, 0, 0, 0.3, 4.0, 0.6], atol=1e-6)
    assert np.all(humans[2] == 0) and list(obs["humans_mask"]) == [1, 1, 0]
    assert env.observation_space.contains(obs)


def test_rows_are_nearest_first_and_cut_or_padded_to_the_slots():
    env = RobotFrame(SocNavEnv("SimpleCircle", n_humans=3), slots=2)
    obs, _ = staged(env, [(0.0, 0.0), (1.0, -4.0), (0.0, -1.0)])  # 4 m, 1 m, 3 m away
    humans = obs["humans"].reshape(2, 7)
    np.testing.assert_allclose(humans[:, 5], [1.0, 3.0], atol=1e-6)  # the 2 nearest
    env = RobotFrame(SocNavEnv("SimpleCircle", n_humans=3), slots=5)
    obs, _ = staged(env, [(0.0, 0.0), (1.0, -4.0), (0.0, -1.0)])
    np.testing.assert_allclose(obs["humans"].reshape(5, 7)[:, 5], [1, 3, 4, 0, 0], atol=1e-6)
    assert list(obs["humans_mask"]) == [1, 1, 1, 0, 0] and env.observation_space.contains(obs)


def test_actions_are_robot_frame_velocities_in_units_of_v_pref():
    env = RobotFrame(SocNavEnv("SimpleCircle", n_humans=1))
    staged(env, [(5.0, 0.0)])  # out of the way
    for _ in range(4):
        obs, *_ = env.step(np.array([1.0, 0.0], dtype=np.float32))  # straight at the goal
    vel = env.unwrapped.agent_states()[1][0]
    np.testing.assert_allclose(vel, [0.0, 1.0], atol=0.02)
    assert obs["robot"][4] == pytest.approx(1.0, abs=0.02)  # forward speed, robot frame
    env.step(np.array([0.0, 0.5], dtype=np.float32))  # +y of the frame: world -x
    for _ in range(3):
        env.step(np.array([0.0, 0.5], dtype=np.float32))
    vel = env.unwrapped.agent_states()[1][0]
    assert vel[0] == pytest.approx(-0.5, abs=0.02) and abs(vel[1]) < 0.05


def test_flat_observations_include_the_scan_and_obstacles():
    lidar = {"sensors": {"lidar": {"enabled": True, "beams": 16, "frame": "goal"}}}
    env = RobotFrame(SocNavEnv("Corridor", config=lidar), flatten=True)
    obs, _ = env.reset(seed=2)
    inner = env.unwrapped.observation_space
    slots = inner["humans"].shape[0] + inner["obstacles"].shape[0]
    assert obs.shape == (6 + slots * 7 + slots + 16,) and env.observation_space.contains(obs)
    parts = gym.spaces.unflatten(env.dict_space, obs)
    np.testing.assert_array_equal(parts["lidar"], env.unwrapped._scan())
    assert parts["humans_mask"][-inner["obstacles"].shape[0] :].all()  # obstacles: present


def test_the_scan_lies_in_the_frame_of_the_rows():
    """A human's row at robot-frame angle a shows on the beam at offset a: the goal-frame
    lidar turns with the rows (a world-frame one is refused, it would not)."""
    from socnav_mj.world.rays import beam_angles

    lidar = {"enabled": True, "beams": 720, "range": 12.0}
    humans = [(2.0, 3.0)]
    scenario = make_scenario(humans, humans, robot_start=(0.0, 0.0), robot_goal=(-3.0, 3.0))
    env = RobotFrame(
        SocNavEnv(
            "SimpleCircle", n_humans=1, config={"sensors": {"lidar": {**lidar, "frame": "goal"}}}
        )
    )
    obs, _ = env.reset(seed=0, options={"scenario": scenario})
    px, py = obs["humans"][:2]
    beam = int(
        np.argmin(np.abs(np.angle(np.exp(1j * (beam_angles(720, 360.0) - math.atan2(py, px))))))
    )
    assert obs["lidar"][beam] == pytest.approx(math.hypot(px, py) - 0.3, abs=0.01)
    assert abs(math.atan2(py, px)) > 1.0  # off the goal axis: a world-frame beam would differ
    with pytest.raises(ConfigError, match="sensors.lidar.frame=goal"):
        RobotFrame(SocNavEnv("SimpleCircle", config={"sensors": {"lidar": lidar}}))


def test_stable_baselines3_checks_and_learns_a_rollout(tmp_path):
    sb3 = pytest.importorskip("stable_baselines3")
    from stable_baselines3.common.env_checker import check_env

    for flatten, policy in ((True, "MlpPolicy"), (False, "MultiInputPolicy")):
        env = RobotFrame(SocNavEnv("SimpleCircle"), flatten=flatten)
        check_env(env)
        model = sb3.PPO(policy, env, n_steps=64, batch_size=32, n_epochs=1, seed=0, device="cpu")
        model.learn(64)
        action, _ = model.predict(env.reset(seed=1)[0], deterministic=True)
        assert action.shape == (2,) and np.all(np.abs(action) <= 1.0)
    # trained with 20 slots on SimpleCircle, evaluated like any policy on Diverse-4 envs
    from socnav_mj.evaluation import EvalTask, evaluate
    from socnav_mj.wrappers import SB3Policy

    env = RobotFrame(SocNavEnv("SimpleCircle"), flatten=True, slots=20)
    model = sb3.PPO("MlpPolicy", env, n_steps=64, batch_size=32, n_epochs=1, seed=0)
    model.learn(64)
    model.save(tmp_path / "ppo.zip")
    factory = functools.partial(SB3Policy.load, str(tmp_path / "ppo.zip"), slots=20)
    res = evaluate([EvalTask("DenseSquare", "diverse")], factory, episodes=2, workers=1)
    assert res["envs"]["DenseSquare/diverse"]["episodes"] == 2
    with pytest.raises(CheckpointError, match="trained with 20 slots .166 inputs., not 12"):
        SB3Policy.load(str(tmp_path / "ppo.zip"), slots=12)


@pytest.mark.parametrize("mode", ["sync", "async"])
def test_gymnasium_vector_envs(mode):
    envs = gym.make_vec(socnav_mj.env_id("SimpleCircle"), num_envs=2, vectorization_mode=mode)
    obs, _ = envs.reset(seed=[0, 1])
    assert obs["robot"].shape == (2, 9) and not np.array_equal(obs["humans"][0], obs["humans"][1])
    obs, reward, terminated, truncated, _ = envs.step(np.zeros((2, 2), dtype=np.float32))
    assert reward.shape == (2,) and obs["humans"].shape[0] == 2
    assert math.isfinite(float(reward.sum()))
    envs.close()


@pytest.mark.filterwarnings("ignore:.*is different from the unwrapped version")
@pytest.mark.parametrize("flatten", [False, True])
def test_robot_frame_passes_gymnasiums_env_checker(flatten):
    """check_env recreates the env from its spec: the wrapper records its arguments."""
    from gymnasium.utils.env_checker import check_env

    env = RobotFrame(gym.make("socnav_mj/SimpleCircle-v0", n_humans=2), flatten=flatten, slots=3)
    check_env(env, skip_render_check=False)
    again = env.spec.make()
    assert isinstance(again, RobotFrame) and (again.flatten, again.slots) == (flatten, 3)


def test_goal_frame_wrappers_refuse_unicycle_robots():
    from socnav_mj.vector import SocNavVectorEnv

    unicycle = {"config": {"robot": {"kinematics": "unicycle"}}}
    with pytest.raises(ConfigError, match="RobotFrame drives holonomic robots"):
        RobotFrame(SocNavEnv("SimpleCircle", **unicycle))
    pytest.importorskip("stable_baselines3")
    from socnav_mj.wrappers import sb3_vec_env

    venv = SocNavVectorEnv("SimpleCircle", num_envs=2, autoreset_mode="same_step", **unicycle)
    with pytest.raises(ConfigError, match=r"sb3_vec_env\(robot_frame=True\) drives holonomic"):
        sb3_vec_env(venv, robot_frame=True)
    assert sb3_vec_env(venv).num_envs == 2  # the env's own (v, omega) actions are fine


def test_sb3_adapter_attributes_and_methods_per_world():
    pytest.importorskip("stable_baselines3")
    from socnav_mj.vector import SocNavVectorEnv
    from socnav_mj.wrappers import sb3_vec_env

    venv = SocNavVectorEnv("SimpleCircle", num_envs=3, autoreset_mode="same_step", n_humans=1)
    vec = sb3_vec_env(venv)
    vec.seed(5)
    vec.reset()
    assert vec.get_attr("theta", indices=[1]) == [venv.theta[1]]
    assert vec.get_attr("num_envs") == [3, 3, 3]
    vec.set_attr("theta", 0.5, indices=[2])
    assert venv.theta[2] == 0.5 and venv.theta[0] != 0.5
    with pytest.raises(ConfigError, match="set it for all worlds"):
        vec.set_attr("dt", 0.1, indices=[0])
    with pytest.raises(ConfigError, match="call it without indices"):
        vec.env_method("reset", indices=[0])
    vec.set_options({"scenario": None})
    with pytest.raises(ConfigError, match="reset options are not supported"):
        vec.reset()


def test_clear_errors_before_reset_and_after_close():
    from socnav_mj.errors import SocNavError
    from socnav_mj.vector import SocNavVectorEnv

    env = SocNavEnv("SimpleCircle", render_mode="rgb_array")
    with pytest.raises(SocNavError, match=r"render\(\) needs an episode"):
        env.render()
    venv = SocNavVectorEnv("SimpleCircle", num_envs=2)
    venv.reset(seed=0)
    venv.close()
    for call in (lambda: venv.step(np.zeros((2, 2))), lambda: venv.reset(seed=0)):
        with pytest.raises(SocNavError, match="this vector env is closed"):
            call()


def test_a_failed_gl_context_is_not_asked_for_again(monkeypatch):
    """MuJoCo's GLFW backend aborts the process on a second try without a display: after
    one failure every render raises the same one-line error without touching GL."""
    import mujoco

    from socnav_mj.errors import SocNavError
    from socnav_mj.world import render

    calls = []

    def no_context(*args, **kwargs):
        calls.append(1)
        raise RuntimeError("gladLoadGL error")

    monkeypatch.setattr(mujoco, "Renderer", no_context)
    monkeypatch.setattr(render, "_GL_FAILURE", None)
    env = SocNavEnv("SimpleCircle", render_mode="rgb_array")
    env.reset(seed=0)
    for _ in range(2):
        with pytest.raises(SocNavError, match="set MUJOCO_GL=egl"):
            env.render()
    assert calls == [1]


def test_copying_an_env_is_a_one_line_error_that_says_what_to_do():
    import copy
    import pickle

    from socnav_mj.errors import SocNavError

    env = gym.make("socnav_mj/SimpleCircle-v0")
    for copier in (pickle.dumps, copy.deepcopy, lambda e: copy.deepcopy(e.unwrapped)):
        with pytest.raises(SocNavError, match=r"make another with gymnasium.make\(env.spec\)"):
            copier(env)
    assert isinstance(gym.make(env.spec).unwrapped, SocNavEnv)


def test_robot_frame_over_a_flattened_env_is_a_one_line_error():
    """It reads the env's Dict observation: over FlattenObservation it says so (a QA pass:
    a TypeError from inside the wrapper)."""
    flat = gym.wrappers.FlattenObservation(SocNavEnv("SimpleCircle"))
    with pytest.raises(ConfigError, match="apply it before observation wrappers"):
        RobotFrame(flat, flatten=True)
