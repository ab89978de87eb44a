"""Regression tests of the simulation audit: every bad input to the simulators and the
experiment framework is an hrc error naming the argument (was numpy's, Python's or a hang);
ordinary inputs give what they gave."""

from __future__ import annotations

import contextlib
import math
import signal
import warnings

import numpy as np
import pytest

import hrc
from hrc.sim import desktop_task, human, reaching, reaching_short_term, task_subjects


@contextlib.contextmanager
def _no_hang(seconds: int = 60):
    """Turn a hang of the old code (an unbounded loop) into a failure, not a stuck run: a
    safety net, not a timing assertion (a correct call returns at once)."""
    def fail(signum, frame):
        raise AssertionError(f"no answer within {seconds} s (the unbounded loop this test guards against)")

    old = signal.signal(signal.SIGALRM, fail)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)


def _rng(seed: int = 0) -> np.random.Generator:
    return np.random.default_rng(seed)


# ---------------------------------------------------------------- 1. HRC_REAL_DATA

def test_real_data_set_to_a_missing_folder_is_an_error(monkeypatch, tmp_path) -> None:
    """A missing folder was read as "HRC_REAL_DATA is not set" (rc 0, rows silently dropped)."""
    from hrc.experiments.framework import real_data_path
    from hrc.experiments.long_term import real_data

    missing = tmp_path / "no-such-folder"
    monkeypatch.setenv("HRC_REAL_DATA", str(missing))
    for name in ("long-term", "short-term"):
        with pytest.raises(hrc.FileReadError, match=f"HRC_REAL_DATA={missing}: no such folder"):
            real_data_path(name)
    with pytest.raises(hrc.FileReadError, match="HRC_REAL_DATA"):
        real_data({})
    # a folder without the recordings the experiment reads
    monkeypatch.setenv("HRC_REAL_DATA", str(tmp_path))
    with pytest.raises(hrc.FileReadError, match="human_motion/kinesis_reach_to_grasp/rtgData.txt, which is not there"):
        real_data({})
    with pytest.raises(hrc.FileReadError, match="folder human_motion/cmu, which is not there"):
        real_data_path("short-term")


def test_short_term_refuses_a_real_data_folder_without_cmu(monkeypatch, tmp_path) -> None:
    from hrc.experiments.framework import Context
    from hrc.experiments.short_term import _config, _datasets

    monkeypatch.setenv("HRC_REAL_DATA", str(tmp_path))
    ctx = Context(name="short-term", out_dir=tmp_path, quick=True)
    with pytest.raises(hrc.FileReadError, match="human_motion/cmu"):
        _datasets(ctx, _config(True), kinds=("CMU",))
    monkeypatch.delenv("HRC_REAL_DATA")  # unset: the rows are not run, no error
    assert _datasets(ctx, _config(True), kinds=("CMU",)) == {"CMU": None, "CMU_cross": None}


def test_real_data_unset_or_present(monkeypatch, tmp_path) -> None:
    from hrc.experiments.framework import real_data_path
    from hrc.experiments.long_term import real_data

    monkeypatch.delenv("HRC_REAL_DATA", raising=False)
    assert real_data_path("long-term") is None and real_data({}) is None
    monkeypatch.setenv("HRC_REAL_DATA", "")  # empty reads as unset
    assert real_data_path("short-term") is None
    (tmp_path / "human_motion" / "cmu").mkdir(parents=True)
    monkeypatch.setenv("HRC_REAL_DATA", str(tmp_path))
    assert real_data_path("short-term") == tmp_path / "human_motion" / "cmu"
    assert real_data_path("planner") is None  # reads no real data: not checked


def test_run_experiment_checks_real_data_before_running(monkeypatch, tmp_path) -> None:
    import hrc.experiments.long_term as lt
    from hrc.experiments import run_experiment

    monkeypatch.setenv("HRC_REAL_DATA", str(tmp_path / "missing"))
    monkeypatch.setattr(lt, "run", lambda ctx: pytest.fail("the experiment ran"))
    with pytest.raises(hrc.FileReadError, match="HRC_REAL_DATA"):
        run_experiment("long-term", tmp_path / "out")
    assert not (tmp_path / "out").exists()


# ---------------------------------------------------------------- 2. output folder

def test_run_experiment_checks_its_output_folder_before_running(monkeypatch, tmp_path) -> None:
    """OUT/NAME a file, or OUT/NAME/results.json a folder, failed after the run."""
    import hrc.experiments.task_model as tm
    from hrc.experiments import run_experiment

    monkeypatch.setattr(tm, "run", lambda ctx: pytest.fail("the experiment ran"))
    (tmp_path / "a").mkdir()
    (tmp_path / "a" / "task-model").write_text("")
    with pytest.raises(NotADirectoryError, match="is a file, not a folder"):
        run_experiment("task-model", tmp_path / "a")
    (tmp_path / "b" / "task-model" / "results.json").mkdir(parents=True)
    with pytest.raises(IsADirectoryError, match="is a folder, not a file"):
        run_experiment("task-model", tmp_path / "b")


# ---------------------------------------------------------------- 3. seed bound

def test_seed_is_bounded_to_32_bits(tmp_path) -> None:
    """A seed of 2**63 passed the check and failed minutes later in a network's fit."""
    from hrc.experiments import run_experiment
    from hrc.experiments.framework import MAX_SEED, check_seed

    assert MAX_SEED == 2**32 - 1
    assert check_seed(2**32 - 1) == 2**32 - 1 and check_seed(np.int64(0)) == 0
    for bad in (2**32, 2**63, 10**30):
        with pytest.raises(hrc.InvalidArgumentError, match=r"seed: expected an integer >= 0 and < 2\*\*32"):
            check_seed(bad)
    with pytest.raises(hrc.InvalidArgumentError, match=r"< 2\*\*32"):
        run_experiment("task-model", tmp_path, seed=2**32)
    assert list(tmp_path.iterdir()) == []
    # the seeds the experiments derive stay within the fits' range (short-term: 10 s + 2 d)
    assert MAX_SEED * 10 + 2 * 5 < 2**63 - 1


def test_safety_predictor_config_bounds_its_seed() -> None:
    """The network's fit takes seeds below 2**63, the validation tracks use seed + 1."""
    from hrc.sim.safety_prediction import LearnedPredictorConfig

    assert LearnedPredictorConfig(seed=2**63 - 2).seed == 2**63 - 2
    for bad in (2**63 - 1, 2**64):
        with pytest.raises(hrc.InvalidArgumentError, match=r"seed: expected an integer <= 2\*\*63 - 2"):
            LearnedPredictorConfig(seed=bad)


# ---------------------------------------------------------------- 4-5. lognormal strokes

def test_lognormal_displacement_before_the_onset_is_zero() -> None:
    """No time after the onset made np.vectorize refuse its empty input."""
    for t in ([0.0], [], [-1.0, 0.0], 0.0):
        out = human.lognormal_displacement(t, 0.0, 0.3)
        assert out.shape == np.shape(t) and not out.any()
    assert human.lognormal_speed([], 1.0, 0.0, 0.3).shape == (0,)


def test_lognormal_stroke_ordinary_values_unchanged() -> None:
    t = np.r_[-0.1, 0.0, np.linspace(0.01, 1.5, 40)]
    mu, sigma = -0.6, 0.27
    z = (np.log(t[2:]) - mu) / (sigma * math.sqrt(2.0))
    want = np.r_[0.0, 0.0, 0.5 * (1.0 + np.vectorize(math.erf)(z))]
    assert np.array_equal(human.lognormal_displacement(t, mu, sigma), want)
    assert np.array_equal(human.lognormal_speed(t, 0.4, mu, sigma)[2:],
                          0.4 / (sigma * math.sqrt(2.0 * math.pi) * t[2:])
                          * np.exp(-((np.log(t[2:]) - mu) ** 2) / (2.0 * sigma**2)))


def test_lognormal_stroke_bounds_sigma_and_mu() -> None:
    """sigma = 1e200 overflowed sigma**2 (OverflowError)."""
    t = [0.5]
    with pytest.raises(hrc.InvalidArgumentError, match="sigma: expected a log-time spread of at most 10, got 1e"):
        human.lognormal_speed(t, 1.0, 0.0, 1e200)
    with pytest.raises(hrc.InvalidArgumentError, match="sigma"):
        human.lognormal_displacement(t, 0.0, 10.5)
    for mu in (1e200, -1e200, 100.5):
        with pytest.raises(hrc.InvalidArgumentError, match=r"mu: expected a log-time delay in \[-100, 100\]"):
            human.lognormal_speed(t, 1.0, mu, 0.3)
    assert np.isfinite(human.lognormal_speed(t, 1.0, 100.0, 10.0)).all()
    assert np.isfinite(human.lognormal_displacement(t, -100.0, 10.0)).all()


# ---------------------------------------------------------------- 6-7. reaching

@pytest.mark.parametrize("rng", [None, 42, np.random.RandomState(0)])
def test_reaching_checks_rng(rng) -> None:
    """None or a seed was an AttributeError on the first draw."""
    with pytest.raises(hrc.InvalidArgumentError, match="rng: expected a numpy.random.Generator"):
        reaching.simulate_action(rng, [0, 0, 0], [0.3, 0, 0])
    for n in (0, 1):
        with pytest.raises(hrc.InvalidArgumentError, match="rng: expected a numpy.random.Generator"):
            reaching.reaching_trials(rng, [0, 0, 0], [0.3, 0, 0], n)


def test_reaching_ordinary_trials_unchanged() -> None:
    a = reaching.reaching_trials(_rng(3), [0, 0, 0], [0.3, 0.1, 0], 2)
    b = [reaching.simulate_action(g, [0, 0, 0], [0.3, 0.1, 0]) for g in [_rng(3)] * 2]
    for x, y in zip(a, b):
        assert np.array_equal(x.x, y.x) and x.duration == y.duration


@pytest.mark.parametrize("m", [0, 1, -1, 2.5, True, np.True_, 10**29, "46", None, np.array([46])])
def test_noisy_axis_profile_checks_m(m) -> None:
    """0 was numpy's zero-size max, 2.5 and True TypeErrors, 10**29 an allocation error."""
    with pytest.raises(hrc.InvalidArgumentError, match="m: expected an integer in"):
        reaching.noisy_axis_profile(_rng(), m)


def test_noisy_axis_profile_ordinary_values_unchanged() -> None:
    t, v = reaching.noisy_axis_profile(_rng(5))
    t2, v2 = reaching.noisy_axis_profile(_rng(5), np.int64(46))
    assert t.shape == v.shape == (46,) and np.array_equal(v, v2) and np.array_equal(t, t2)
    assert reaching.noisy_axis_profile(_rng(5), 2)[1].shape == (2,)
    # m is checked before any draw: the stream after a refusal is the stream untouched
    g = _rng(5)
    with pytest.raises(hrc.InvalidArgumentError):
        reaching.noisy_axis_profile(g, 0)
    assert np.array_equal(reaching.noisy_axis_profile(g)[1], v)


# ---------------------------------------------------------------- 8. collaboration

def test_run_task_refuses_a_frame_rate_it_cannot_finish() -> None:
    """frame_rate = 1e300 never returned (one loop turn per frame up to the time limit)."""
    from hrc.sim import collaboration

    plan = next(iter(desktop_task.plans()))
    for rate in (1e300, 1e5):
        with _no_hang(), pytest.raises(hrc.InvalidArgumentError, match="cfg.frame_rate: .* frames; expected at most"):
            collaboration.run_task(plan, "none", _rng(), collaboration.CellConfig(frame_rate=rate))
    out = collaboration.run_task(plan, "ours", _rng(1))
    assert out.completion_s > 0 and out.switches >= 0


# ---------------------------------------------------------------- 9. safety scenario

@pytest.mark.parametrize("kw", [
    {"dt": 1e-300},
    {"normal_duration": 1e5},
    {"aggressive_duration": 2.1e4},
    {"aggressive_hold": 1e5},
    {"normal_speed": (1e-300, 0.6)},
    {"aggressive_speed": (1e-300, 1.6)},
])
def test_scenario_config_bounds_the_steps_of_a_trial(kw) -> None:
    """dt = 1e-300 hung Scenario.trial; a speed of 1e-300 overflowed int(round(...))."""
    from hrc.sim.safety_scenario import ScenarioConfig

    with pytest.raises(hrc.InvalidArgumentError, match="steps of dt = .*expected at most 1000000"):
        ScenarioConfig(**kw)


def test_shipped_scenario_config_is_far_inside_the_step_cap() -> None:
    from hrc.sim.safety_scenario import MAX_TRIAL_STEPS, ScenarioConfig

    c = ScenarioConfig()
    assert max(c.normal_duration, c.aggressive_duration) / c.dt * 1000 <= MAX_TRIAL_STEPS
    assert ScenarioConfig(dt=0.001, normal_duration=60.0).normal_duration == 60.0


# ---------------------------------------------------------------- 10. task subjects

def _task():
    from hrc.planning.tasks import SCENARIOS

    model = next(iter(SCENARIOS.values()))()
    return model, task_subjects.make_subjects(model, _rng(), 1)[0]


class _Policy:
    name = "fixed"

    def __init__(self, choice) -> None:
        self.choice = choice

    def reset(self, rng) -> None:
        pass

    def choose(self, view):
        return self.choice(view) if callable(self.choice) else self.choice


@pytest.mark.parametrize("choice, err, msg", [
    ("x", hrc.InvalidArgumentError, "policy fixed: choose.view.: expected an integer action id, got 'x'"),
    ([1], hrc.InvalidArgumentError, "expected an integer action id, got \\[1\\]"),
    (True, hrc.InvalidArgumentError, "expected an integer action id, got bool"),
    (1.0, hrc.InvalidArgumentError, "expected an integer action id"),
    (999, hrc.UnknownNameError, "policy fixed: choose.view.: unknown action 999"),
    (lambda view: view.started[0] if view.started else None, hrc.InvalidArgumentError,
     "returned action .*, which has already started"),
])
def test_run_trial_names_the_policy_that_chose_badly(choice, err, msg) -> None:
    """Was RuntimeError (an invalid id) or TypeError (an unhashable choice)."""
    model, subject = _task()
    with pytest.raises(err, match=msg):
        task_subjects.run_trial(model, subject, _Policy(choice), _rng())


def test_run_trial_refuses_an_action_outside_the_robot_capability() -> None:
    model, subject = _task()
    first = sorted(model.actions)[0]
    with pytest.raises(hrc.InvalidArgumentError, match="is not one the robot can do"):
        task_subjects.run_trial(model, subject, _Policy(first), _rng(), robot_capability=set(model.actions) - {first})


def test_subject_duration_checks_its_arguments() -> None:
    """An unknown action was a KeyError, rng=None an AttributeError."""
    model, subject = _task()
    a = sorted(model.actions)[0]
    with pytest.raises(hrc.UnknownNameError, match="a: unknown action 999"):
        subject.duration(model, 999, _rng())
    for bad in ("1", [1], True, 1.5):
        with pytest.raises(hrc.InvalidArgumentError, match="a: expected an integer action id"):
            subject.duration(model, bad, _rng())
    with pytest.raises(hrc.InvalidArgumentError, match="rng: expected a numpy.random.Generator"):
        subject.duration(model, a, None)
    with pytest.raises(hrc.InvalidArgumentError, match="model: expected"):
        subject.duration(None, a, _rng())
    other = task_subjects.Subject("s", 1.0, {}, (), 0.1, 0.5)
    with pytest.raises(hrc.UnknownNameError, match="has no duration factor for action"):
        other.duration(model, a, _rng())
    want = model.actions[a].human_time * subject.speed * subject.jitter[a] * float(np.exp(_rng().normal(0.0, subject.noise)))
    assert subject.duration(model, a, _rng()) == want
    assert subject.duration(model, np.int64(a), _rng()) == want


def test_ordinary_trial_unchanged_by_the_checks() -> None:
    model, subject = _task()

    class Idle(_Policy):
        pass

    r = task_subjects.run_trial(model, subject, Idle(None), _rng(2))
    assert sorted(r.human_actions) == sorted(model.actions) and r.robot_actions == 0 and r.conflicts == 0


# ---------------------------------------------------------------- 11. reaching_short_term, names

@pytest.mark.parametrize("kw, msg", [
    ({"shift": 1e300}, "shift: expected at most 1000"),
    ({"jitter": 1e300}, "jitter: expected at most 1000"),
    ({"pace_drift": 1e308}, "pace_drift: expected at most 1000"),
])
def test_tv_trial_bounds_its_time_noise(kw, msg) -> None:
    """shift or jitter = 1e300 gave inf/NaN positions with numpy's overflow warnings."""
    with pytest.raises(hrc.InvalidArgumentError, match=msg):
        reaching_short_term.tv_trial(reaching_short_term.TV_PARAMS[0], _rng(), **kw)


def test_tv_trial_refuses_overflowing_positions_without_warnings() -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(hrc.NumericalError, match="positions overflow"):
            reaching_short_term.tv_trial(reaching_short_term.TV_PARAMS[0], _rng(), duration=1e200, dt=1e196)
        p = reaching_short_term.tv_trial(reaching_short_term.TV_PARAMS[0], _rng(), shift=1000.0, jitter=1000.0,
                                         pace_drift=1000.0)
    assert p.shape == (101, 3) and np.isfinite(p).all()


def test_tv_and_ti_ordinary_trials_unchanged() -> None:
    """The experiment's settings: the positions are the formula's, bit for bit."""
    g, ref = _rng(7), _rng(7)
    p = reaching_short_term.tv_trial(reaching_short_term.TV_PARAMS[1], g, shift=1.0, jitter=0.005)
    w = ref.uniform(-1.0, 1.0)
    t = np.arange(101) * 0.05 + w + ref.uniform(-0.005, 0.005, 101)
    a, b = np.array(reaching_short_term.TV_PARAMS[1][0::2]), np.array(reaching_short_term.TV_PARAMS[1][1::2])
    assert np.array_equal(p, a * t[:, None] ** 2 + b * t[:, None])
    assert reaching_short_term.ti_trial(reaching_short_term.TI_PARAMS[0], _rng(), steps=50).shape == (50, 3)


def test_ti_trial_caps_its_steps() -> None:
    """steps = 10**29 was numpy's "array is too big" ValueError."""
    for steps in (10**29, reaching_short_term.MAX_SAMPLES + 1):
        with pytest.raises(hrc.InvalidArgumentError, match="steps: expected at most 10000000 samples"):
            reaching_short_term.ti_trial(reaching_short_term.TI_PARAMS[0], _rng(), steps=steps)


def test_names_given_as_arrays_are_refused() -> None:
    """An array where a name is expected was numpy's "truth value of an array is ambiguous"."""
    with pytest.raises(hrc.UnknownNameError, match="done\\[0\\]: unknown action array.*expected one of: H1"):
        desktop_task.consistent_plans(np.array([["H1", "H2"], ["H1", "H2"]]))
    with pytest.raises(hrc.UnknownNameError, match="done\\[1\\]"):
        desktop_task.consistent_plans(("H1", np.array(["H2", "H3"])))
    with pytest.raises(hrc.UnknownNameError, match="kind: expected 'TI' or 'TV'"):
        reaching_short_term.dataset(np.array(["TI", "TV"]), _rng(), 1)
    trial = human.simulate_trial(next(iter(desktop_task.plans())), human.sample_subject(_rng()), _rng())
    with pytest.raises(hrc.UnknownNameError, match="reading: expected 'visible' or 'step'"):
        trial.plan_labels(np.zeros((2, 2)))
    # names as names: unchanged
    assert desktop_task.consistent_plans(np.array(["H1"])) == desktop_task.consistent_plans(("H1",))
    assert len(desktop_task.consistent_plans(())) == len(desktop_task.plans())
    labels = trial.plan_labels("visible")
    assert len(labels) == len(trial.plan_labels("step")) and all(isinstance(s, frozenset) for s in labels)
    assert len(reaching_short_term.dataset("TI", _rng(), 1)) == 2
