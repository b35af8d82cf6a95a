"""The MX-28 motor model, latency, sensors and randomised episodes, against real DART."""

from __future__ import annotations

import math
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import dartpy as dart
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from symgait.robot import JOINT_NAMES, N_JOINTS, joint_index
from symgait.sim import (ConfigError, MX28Actuators, MX28Params, Randomization, SensorParams, Simulation,
                         WorldConfig, episode_seed, run_episode)
from symgait.sim.bench import StandingController
from symgait.walking import FormulaController, baseline_controller, hand_tuned_spec

PARAMS = MX28Params()


def _rig(load: float, params: MX28Params = PARAMS, dt: float = 0.001):
    """One MX-28 turning a vertical-axis disc (no gravity torque) against a constant load torque."""
    world = dart.simulation.World()
    world.setGravity([0.0, 0.0, 0.0])
    world.setTimeStep(dt)
    skeleton = dart.dynamics.Skeleton("rig")
    props = dart.dynamics.RevoluteJointProperties()
    props.mAxis = [0.0, 0.0, 1.0]
    joint, body = skeleton.createRevoluteJointAndBodyNodePair(None, props)
    inertia = dart.dynamics.Inertia()
    inertia.setMass(0.1)
    inertia.setMoment(2e-4 * np.eye(3))
    body.setInertia(inertia)
    world.addSkeleton(skeleton)
    actuators = MX28Actuators(skeleton, [0], params)
    return world, skeleton, joint, actuators


def _steady_speed(load: float, params: MX28Params = PARAMS) -> float:
    world, skeleton, joint, actuators = _rig(load, params)
    actuators.set_goal(np.array([1e3]))   # far away: the duty saturates at +1
    speeds = []
    for step in range(1500):
        actuators.apply(skeleton.getPositions())
        # a constant load against the motion, added to the servo's force
        joint.setForce(0, joint.getForce(0) - load)
        world.step()
        if step >= 1000:
            speeds.append(float(skeleton.getVelocities()[0]))
    return float(np.mean(speeds))


@pytest.mark.parametrize("params", [PARAMS, MX28Params.v2()], ids=["load-friction", "mx28-motor-2"])
@pytest.mark.parametrize("share", [0.0, 0.25, 0.5, 0.75, 0.95])
def test_full_duty_runs_on_the_output_torque_speed_line(params, share):
    # Driving a load, the servo settles where its output line (the motor's, less the gears' friction)
    # meets the load; without load friction that line is the datasheet's.
    load = share * params.output_torque(0.0)
    omega = _steady_speed(load, params)
    assert omega > 0
    assert load == pytest.approx(params.output_torque(omega), abs=0.03 * params.stall_torque)


def test_without_load_friction_the_output_line_is_the_datasheets():
    v2 = MX28Params.v2()
    for omega in (0.5, 2.0, 4.0):
        datasheet = v2.stall_torque * (1 - omega / v2.no_load_speed)
        assert v2.output_torque(omega) == pytest.approx(datasheet, abs=v2.coulomb_friction + 0.01)


@pytest.mark.parametrize("params", [PARAMS, MX28Params.v2()], ids=["load-friction", "mx28-motor-2"])
def test_the_servo_stalls_at_its_output_stall_torque(params):
    stall = params.output_torque(0.0)
    assert abs(_steady_speed(stall + 0.1, params)) < 0.1 * params.no_load_speed
    assert _steady_speed(stall - 0.3, params) > 0


def test_the_gears_hold_a_static_load_the_motor_alone_would_let_sag():
    # The load friction helps the motor hold: a static load sags the joint by about
    # load / holding_stiffness (the P-gain test below checks that), well under what the same servo
    # without load friction sags (BAM's MX-64: 1.5 times less).
    v2 = MX28Params.v2()
    sag_v2 = _static_sag(0.3, v2)
    assert sag_v2 == pytest.approx(0.3 / v2.holding_stiffness + v2.backlash / 2, abs=2 * 2 * math.pi / v2.encoder_counts)
    assert _static_sag(0.3, PARAMS) < 0.8 * sag_v2


def _static_sag(load: float, params: MX28Params) -> float:
    world, skeleton, joint, actuators = _rig(load, params)
    actuators.set_goal(np.array([0.0]))
    for _ in range(3000):
        actuators.apply(skeleton.getPositions())
        joint.setForce(0, joint.getForce(0) - load)
        world.step()
    return -float(skeleton.getPositions()[0])


def test_stiffness_near_the_goal_follows_the_p_gain():
    # Within the linear band a static load L sags the joint by L / holding stiffness (plus the dead band).
    for p_gain in (32.0, 64.0):
        params = replace(PARAMS, p_gain=p_gain)
        sag = _static_sag(0.3, params)
        expected = 0.3 / params.holding_stiffness + params.backlash / 2
        assert sag == pytest.approx(expected, abs=2 * 2 * math.pi / params.encoder_counts)


def test_walking_stays_inside_the_torque_speed_envelope_and_the_old_servo_did_not():
    world = WorldConfig(randomization=None)
    new = run_episode(baseline_controller(), world, 3.0, record=False)
    old = run_episode(baseline_controller(), WorldConfig.legacy(), 3.0, record=False)
    assert new.envelope_fraction == 0.0
    assert new.peak_power <= PARAMS.motor_stall_torque * PARAMS.no_load_speed / 4 * 1.02
    assert old.envelope_fraction > 0.01


class _StepTarget:
    """Holds the standing crouch, then steps one joint's target by 0.2 rad at t_step."""

    def __init__(self, t_step: float, joint: str):
        self.base = StandingController().targets
        self.t_step, self.index = t_step, joint_index(joint)

    def reset(self):
        pass

    def step(self, t, observation):
        q = self.base.copy()
        if t >= self.t_step - 1e-9:
            q[self.index] += 0.2
        return q


@pytest.mark.parametrize("latency", [0.0, 0.008, 0.016])
def test_a_step_in_a_target_reaches_the_servo_one_latency_later(latency):
    joint = "j_thigh1_l"   # hip roll: its goal step is the only change at the step time
    config = WorldConfig(randomization=None, latency=latency)
    sim = Simulation(config)
    forces = []

    def hook(world_step):
        dof = sim.physics.model.dof_of_joint[joint_index(joint)]

        def step():
            forces.append(float(sim.physics.actuators.duty[dof]))
            world_step()
        return step

    t_step = 0.2   # tick 25 of 8 ms
    sim.run(_StepTarget(t_step, joint), 0.4, record=False, step_hook=hook)
    first_step = int(round(t_step / config.time_step))
    jumps = [i for i in range(1, len(forces)) if abs(forces[i] - forces[i - 1]) > 0.5]
    assert jumps and jumps[0] == first_step + config.latency_steps


def test_randomised_episodes_are_bit_identical_per_seed_and_differ_across_seeds():
    config = WorldConfig()
    a = run_episode(baseline_controller(), config, 2.0, seed=11)
    b = run_episode(baseline_controller(), config, 2.0, seed=11)
    c = run_episode(baseline_controller(), config, 2.0, seed=12)
    assert a.timeseries.equals(b.timeseries) and a.metrics() == b.metrics()
    assert not a.timeseries.equals(c.timeseries)
    # the nominal world is one world whatever the seed draws; only the sensor noise differs
    nominal = WorldConfig(randomization=None)
    d = run_episode(baseline_controller(), nominal, 1.0, seed=11)
    e = run_episode(baseline_controller(), nominal, 1.0, seed=12)
    assert d.timeseries["com_z"].iloc[0] == e.timeseries["com_z"].iloc[0]
    assert not d.timeseries["gyro_x"].equals(e.timeseries["gyro_x"])


def test_episode_seeds_depend_on_run_condition_and_episode_only():
    seeds = {episode_seed(r, c, k) for r in range(3) for c in range(3) for k in range(3)}
    assert len(seeds) == 27
    assert episode_seed(5, 1, 2) == episode_seed(5, 1, 2)
    with pytest.raises(ValueError):
        episode_seed(-1, 0, 0)


def test_feedback_reads_the_sensor_model_not_the_truth():
    r = run_episode(StandingController(), WorldConfig(), 1.0, seed=3)
    ts = r.timeseries
    gyro_step = 2 * SensorParams().gyro_range / 2 ** SensorParams().adc_bits
    counts = ts["gyro_y"] / gyro_step
    assert np.allclose(counts, np.rint(counts), atol=1e-9)          # 10-bit CM-730 readings
    assert (ts["pitch"] - ts["pitch_true"]).abs().max() > 1e-4      # an estimate, not the truth
    assert (ts["pitch"] - ts["pitch_true"]).abs().max() < 0.05
    res = 2 * math.pi / MX28Params().encoder_counts
    for name in JOINT_NAMES[:4]:
        q = ts[f"q_{name}"] / res
        assert np.allclose(q, np.rint(q), atol=1e-6)                 # 12-bit encoder readings
    # ideal sensors (the old model) give the truth
    ideal = run_episode(StandingController(), WorldConfig.legacy(), 0.5).timeseries
    assert np.array_equal(ideal["pitch"], ideal["pitch_true"])


def test_foot_loads_are_averaged_over_the_period():
    standing = run_episode(StandingController(), WorldConfig(randomization=None), 2.0).timeseries
    loads = standing[["load_l", "load_r"]].sum(axis=1).iloc[-50:]
    assert loads.mean() == pytest.approx(1.0, rel=0.02)
    # one solver step's forces jump between corners; the mean over four samples varies no more than two
    instant = run_episode(StandingController(), WorldConfig(randomization=None,
                                                            sensors=SensorParams(force_samples=2)),
                          2.0).timeseries
    assert standing["fsr_l_fl"].iloc[-100:].std() <= instant["fsr_l_fl"].iloc[-100:].std() + 1e-12


def test_a_push_moves_the_robot():
    calm = run_episode(StandingController(), WorldConfig(randomization=Randomization(posture=0.0)), 1.5,
                       seed=4, record=False)
    push = Randomization(posture=0.0, push_force=15.0, push_duration=0.1, push_window=(0.5, 0.6))
    pushed = run_episode(StandingController(), WorldConfig(randomization=push), 1.5, seed=4, record=False)
    assert abs(pushed.distance - calm.distance) > 0.002 or pushed.lateral_drift > calm.lateral_drift + 0.002


@pytest.mark.parametrize("bad, words", [
    (dict(friction=0.0), "friction"),
    (dict(latency=-0.008), "latency"),
    (dict(latency=0.0085), "latency"),
    (dict(actuator="stepper"), "actuator"),
])
def test_bad_world_settings_say_what_to_fix(bad, words):
    with pytest.raises(ConfigError, match=words):
        WorldConfig(**bad)


@pytest.mark.parametrize("make", [
    lambda: SensorParams(gyro_noise=-0.1),
    lambda: SensorParams(force_samples=3),
    lambda: MX28Params(stall_torque=0.0),
    lambda: MX28Params(backlash=-1.0),
    lambda: Randomization(friction=1.5),
    lambda: Randomization(push_window=(3.0, 1.0)),
])
def test_bad_model_parameters_raise(make):
    with pytest.raises(ValueError):
        make()


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "symgait.cli", *args], capture_output=True, text=True,
                          timeout=120)


@pytest.mark.parametrize("world, args", [
    ('{"sensors": {"gyro_noise": -1}}', ()),
    ('{"friction": 0}', ()),
    ('{"randomization": {"friction": 2}}', ()),
    (None, ("--episodes", "0")),
])
def test_bad_settings_on_the_command_line_exit_2_with_one_line(tmp_path, world, args):
    extra = list(args)
    if world is not None:
        path = tmp_path / "world.json"
        path.write_text(world)
        extra += ["--world", str(path)]
    out = tmp_path / "out"
    proc = _cli("simulate", "--duration", "1", "--out", str(out), *extra)
    assert proc.returncode == 2, proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1 and "error" in proc.stderr
    assert not out.exists()


def test_world_settings_round_trip_through_json():
    config = WorldConfig(slope_deg=3.0, latency=0.016, sensors=SensorParams(gyro_noise=0.02),
                         randomization=Randomization(push_force=5.0))
    assert WorldConfig.from_dict(config.to_dict()) == config
    assert WorldConfig.from_dict(WorldConfig.legacy().to_dict()) == WorldConfig.legacy()
    assert config.model_version != WorldConfig.legacy().model_version
    assert N_JOINTS == 20


@pytest.mark.parametrize("old", [WorldConfig.mx28_v1, WorldConfig.mx28_v2], ids=["mx28-motor-1", "mx28-motor-2"])
def test_a_world_saved_by_an_older_model_loads_as_that_model(old):
    """Its saved MX-28 table lacks the gears' load-friction fields, its world the torso's centre of mass:
    its own model's values fill them."""
    saved = old().to_dict()
    for name in ("motor_torque_factor", "load_friction", "load_friction_stribeck", "stribeck_speed",
                 "stribeck_exponent", "load_friction_joints"):
        del saved["mx28"][name]
    del saved["torso_com"]
    loaded = WorldConfig.from_dict(saved)
    assert loaded == old() and loaded.model_version == old().model_version != WorldConfig().model_version
    assert not loaded.mx28.load_friction_on and WorldConfig().mx28.load_friction_on
    assert loaded.torso_com == "webots" != WorldConfig().torso_com


def test_a_world_saved_by_mx28_motor_3_loads_with_its_torso():
    saved = WorldConfig.mx28_v3(latency=0.016).to_dict()
    del saved["torso_com"]
    loaded = WorldConfig.from_dict(saved)
    assert loaded == WorldConfig.mx28_v3(latency=0.016) and loaded.model_version == "mx28-motor/3"
    assert WorldConfig().model_version == "mx28-motor/4"
    assert WorldConfig.from_dict(WorldConfig().to_dict()) == WorldConfig()
    # a combination no version had is named as such, never as the version it is not
    assert WorldConfig.mx28_v2(torso_com="cad").model_version == "mx28-motor/2+cad-torso"


def test_the_urdf_carries_the_cad_torso_centre_of_mass():
    from symgait.sim._model import TORSO, TORSO_COMS, load_robot

    for name, com in TORSO_COMS.items():
        torso = load_robot(torso_com=name).skeleton.getBodyNode(TORSO)
        assert torso.getLocalCOM().tolist() == pytest.approx(list(com), abs=1e-12)
    with pytest.raises(ValueError, match="choose one of cad, webots"):
        load_robot(torso_com="mesh")
    text = (Path(__file__).resolve().parents[1] / "models" / "darwin_op.urdf").read_text()
    assert '<origin xyz="-0.019268 -0.003053 -0.038651"' in text


# The compiled servo law (sim/_servo.c) against the numpy one, on the same skeleton state.
_RIG_WORLD = None


def _robot_actuators():
    global _RIG_WORLD
    if _RIG_WORLD is None:
        _RIG_WORLD = Simulation(WorldConfig()).physics
    physics = _RIG_WORLD
    skeleton = physics.model.skeleton
    compiled = MX28Actuators(skeleton, physics.model.dof_of_joint, PARAMS, strength=1.07, coulomb_scale=0.6)
    numpy_law = MX28Actuators(skeleton, physics.model.dof_of_joint, PARAMS, strength=1.07, coulomb_scale=0.6,
                              compiled=False)
    return skeleton, compiled, numpy_law


def _both_laws(q, omega, goal):
    skeleton, compiled, numpy_law = _robot_actuators()
    n = skeleton.getNumDofs()
    logs = {law: (np.zeros((3, n)), np.zeros((2, n)), np.zeros((2, n))) for law in ("c", "numpy")}
    out = {}
    for name, law in (("c", compiled), ("numpy", numpy_law)):
        q_log, force_log, duty_log = logs[name]
        q_log[1] = q
        skeleton.setVelocities(omega)
        law.set_goal(goal)
        before, after, _ = law.bind(q_log, force_log, duty_log, 0.001)
        before(1)
        if after is not None:
            after(1)
        out[name] = (law.force.copy(), law.duty.copy(), force_log[1].copy(), duty_log[1].copy(),
                     np.asarray(skeleton.getForces()).copy())
    return out


def test_the_compiled_servo_law_is_built_here():
    from symgait.sim._kernel import servo_functions

    assert servo_functions() is not None   # a C compiler is part of the test environment


_finite = st.floats(min_value=-4.0, max_value=4.0, allow_nan=False)
_any = st.one_of(_finite, st.sampled_from([0.0, -0.0, math.inf, -math.inf, math.nan, 1e300]))


@pytest.mark.filterwarnings("ignore:invalid value:RuntimeWarning")
@settings(max_examples=60, deadline=None)
@given(q=st.lists(_any, min_size=26, max_size=26), omega=st.lists(_finite, min_size=26, max_size=26),
       goal=st.lists(_finite, min_size=26, max_size=26), ties=st.lists(st.integers(-2048, 2047), min_size=26,
                                                                        max_size=26))
def test_the_compiled_servo_law_gives_numpys_forces_bit_for_bit(q, omega, goal, ties):
    resolution = 2 * math.pi / PARAMS.encoder_counts
    q = np.array(q)
    q[::3] = (np.array(ties[::3]) + 0.5) * resolution   # encoder readings exactly half a count apart
    out = _both_laws(q, np.array(omega), np.array(goal))
    for c_value, numpy_value in zip(out["c"], out["numpy"]):
        assert c_value.tobytes() == numpy_value.tobytes()


@pytest.mark.filterwarnings("ignore:invalid value:RuntimeWarning")
@settings(max_examples=40, deadline=None)
@given(steps=st.integers(1, 20), seed=st.integers(0, 2 ** 32 - 1), nan=st.booleans(),
       dt=st.sampled_from([0.001, 0.002, 0.0005]))
def test_the_compiled_period_bookkeeping_gives_numpys_figures_bit_for_bit(steps, seed, nan, dt):
    skeleton, compiled, numpy_law = _robot_actuators()
    n = skeleton.getNumDofs()
    rng = np.random.default_rng(seed)
    q_log = np.cumsum(rng.normal(0.0, 5e-3, (steps + 1, n)), axis=0)
    force_log = rng.normal(0.0, 1.0, (steps, n)) * 10.0 ** rng.integers(-6, 1, (steps, n))
    duty_log = np.clip(rng.normal(0.0, 0.8, (steps, n)), -1.0, 1.0)
    still = rng.integers(steps)
    q_log[still + 1] = q_log[still]            # a step without motion: zero power, any torque
    if nan:
        q_log[rng.integers(steps + 1), rng.integers(n)] = math.nan
        duty_log[rng.integers(steps), rng.integers(n)] = math.nan
    figures = []
    for law in (compiled, numpy_law):
        logs = q_log.copy(), force_log.copy(), duty_log.copy()
        figures.append(law.bind(*logs, dt)[2]())
    (c_work, c_peak, *c_counts), (np_work, np_peak, *np_counts) = figures
    assert c_work.hex() == np_work.hex() and c_counts == np_counts
    # Equal as numbers (the sign of a zero peak may differ: the episode's max with 0 W drops it).
    assert c_peak == np_peak or (math.isnan(c_peak) and math.isnan(np_peak))


def test_an_episode_is_the_same_with_either_servo_law():
    episodes = []
    for fidelity in ("fast", "reference"):   # reference: the numpy law (and every collision box)
        episodes.append(run_episode(baseline_controller(), WorldConfig(fidelity=fidelity), 2.0, seed=3))
    a, b = episodes
    assert a.distance == b.distance and a.energy == b.energy and a.peak_power == b.peak_power
    assert a.timeseries.equals(b.timeseries)


def test_without_a_c_compiler_the_numpy_law_runs_with_a_warning_and_the_same_result(tmp_path):
    script = ("import warnings; warnings.simplefilter('always')\n"
              "from symgait.sim import WorldConfig, run_episode\n"
              "from symgait.walking import baseline_controller\n"
              "print(run_episode(baseline_controller(), WorldConfig(), 1.0, seed=2).distance.hex())\n")
    env = {**__import__("os").environ, "CC": "no-such-compiler-xyz", "SYMGAIT_CACHE": str(tmp_path)}
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, env=env, timeout=120)
    assert done.returncode == 0, done.stderr
    assert "the compiled servo law is unavailable" in done.stderr and "numpy law runs instead" in done.stderr
    expected = run_episode(baseline_controller(), WorldConfig(), 1.0, seed=2).distance.hex()
    assert done.stdout.strip() == expected


def test_an_unwritable_cache_builds_the_servo_law_in_the_temporary_directory(tmp_path):
    blocker = tmp_path / "a-file"
    blocker.write_text("")   # the cache root is a file: no directory can be made under it
    script = ("import warnings; warnings.simplefilter('error')\n"
              "from symgait.sim._kernel import servo_functions\n"
              "print(servo_functions() is not None)\n")
    env = {**__import__("os").environ, "SYMGAIT_CACHE": str(blocker), "TMPDIR": str(tmp_path)}
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, env=env, timeout=120)
    assert done.returncode == 0 and done.stdout.strip() == "True", done.stderr
    assert list(tmp_path.glob("symgait-kernels-*/_servo-*.so"))


# The compiled stepper (sim/_stepper.c) runs a control period's physics steps from C.

def test_the_compiled_stepper_is_built_here():
    from symgait.sim._kernel import stepper_function

    assert stepper_function() is not None   # Python.h is part of the test environment


def test_an_episode_is_the_same_stepped_from_c_or_from_python(monkeypatch):
    from symgait.sim import _actuator

    config = WorldConfig(randomization=Randomization(push_force=15.0, push_window=(0.5, 0.8)))
    spec = hand_tuned_spec("cpg-short-fb")   # recorded, every sensor: the stepper samples the foot forces
    results = []
    for stepper in (_actuator.stepper_function, lambda: None):   # None: the Python loop, compiled law
        monkeypatch.setattr(_actuator, "stepper_function", stepper)
        for record in (True, False):
            results.append(run_episode(FormulaController(spec), config, 1.5, seed=4, record=record))
    c_recorded, c_unrecorded, py_recorded, py_unrecorded = results
    assert c_recorded.timeseries.equals(py_recorded.timeseries)
    for a, b in ((c_recorded, py_recorded), (c_unrecorded, py_unrecorded)):
        assert (a.distance, a.energy, a.peak_power, a.envelope_fraction) == \
               (b.distance, b.energy, b.peak_power, b.envelope_fraction)


def test_the_stepper_calls_the_step_hook_at_every_physics_step_and_passes_its_exceptions_on():
    calls = []

    def counting(step):
        def counted():
            calls.append(1)
            step()
        return counted
    Simulation(WorldConfig()).run(baseline_controller(), 0.4, record=False, step_hook=counting)
    assert len(calls) == 400

    def failing(step):
        def fail():
            if len(calls) > 450:
                raise KeyboardInterrupt("stop here")
            calls.append(1)
            step()
        return fail
    with pytest.raises(KeyboardInterrupt, match="stop here"):
        Simulation(WorldConfig()).run(baseline_controller(), 0.4, record=False, step_hook=failing)


def test_a_sample_mask_of_the_wrong_length_is_refused_before_the_stepper_reads_it():
    skeleton, compiled, _ = _robot_actuators()
    n = skeleton.getNumDofs()
    logs = np.zeros((9, n)), np.zeros((8, n)), np.zeros((8, n))
    with pytest.raises(ValueError, match="one entry per physics step of the period"):
        compiled.stepper(*logs, 0.001, step=lambda: None, sample=lambda: None, sample_mask=[True] * 4)
