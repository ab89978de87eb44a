"""Arguments of the extension that are not numbers or arrays: names, flags, paths and objects
of hrc's own classes. pyo3's own conversion raised its TypeError on a value of the wrong type
(a UnicodeEncodeError on a str with no UTF-8 form), outside ``hrc.HrcError``; each is now an
hrc error naming what was expected, pyo3's note naming the argument. Valid values in each
accepted form (a str subclass, a numpy bool, a pathlib.Path, a tuple for a list) give the same
result as the plain form.
"""

from __future__ import annotations

import os
import pathlib
from typing import Callable

import numpy as np
import pytest

import hrc
from hrc.safety import lrmate200id7l, lrmate200id7l_urdf

LIBRARY = {"ab": [1, 2], "ba": [2, 1]}
Q = np.zeros(6)


def _caps() -> hrc.Capsules:
    return hrc.Capsules([[0.5, 0.0, 0.3]], [[0.5, 0.0, 0.6]], [0.05])


def _recognizer() -> hrc.PlanRecognizer:
    rec = hrc.PlanRecognizer(hrc.PlanLibrary(LIBRARY))
    rec.update(1)
    return rec


def _note_names(err: pytest.ExceptionInfo, arg: str) -> None:
    notes = getattr(err.value, "__notes__", [])
    assert any(f"'{arg}'" in n for n in notes), (str(err.value), notes)


def _result(r: object) -> object:
    """A comparable form of a call's result."""
    if isinstance(r, hrc.DtwResult):
        return (r.distance, r.raw, r.end, r.row.tobytes(), None if r.path is None else r.path.tobytes())
    if isinstance(r, np.ndarray):
        return r.tobytes()
    if isinstance(r, tuple):
        return tuple(_result(v) for v in r)
    if isinstance(r, dict):
        return {k: _result(v) for k, v in r.items()}
    return repr(r)


class Text(str):
    """A str subclass: still a name."""


# ----------------------------------------------------------------------------- names (str)


def _text_arguments() -> dict[str, tuple[Callable[[object], object], str]]:
    """Every str argument of the extension: a call taking it, and a valid value."""
    robot = lrmate200id7l()
    xml = lrmate200id7l_urdf().read_text()
    return {
        "dtw step_pattern": (lambda s: hrc.dtw([0.0, 1.0], [0.0, 1.0, 1.0], step_pattern=s), "symmetric1"),
        "dtw metric": (lambda s: hrc.dtw([0.0, 1.0], [0.0, 1.0, 1.0], metric=s), "euclidean"),
        "oedtw step_pattern": (lambda s: hrc.oedtw([0.0, 1.0], [0.0, 1.0, 1.0], step_pattern=s), "asymmetric"),
        "oedtw metric": (lambda s: hrc.oedtw([1, 2], [1, 2, 3], metric=s), "mismatch"),
        "OpenEndDtw step_pattern": (lambda s: hrc.OpenEndDtw([0.0, 1.0], step_pattern=s).push(0.5), "symmetric1"),
        "OpenEndDtw metric": (lambda s: hrc.OpenEndDtw([1, 2], metric=s).push(1), "mismatch"),
        "PlanRecognizer step_pattern": (
            lambda s: hrc.PlanRecognizer(hrc.PlanLibrary(LIBRARY), step_pattern=s).update(1), "symmetric1"),
        "PlanLibrary.__getitem__ name": (lambda s: hrc.PlanLibrary(LIBRARY)[s], "ba"),
        "PlanRecognizer.next_actions plan": (lambda s: _recognizer().next_actions(s), "ab"),
        "PlanRecognizer.match_end plan": (lambda s: _recognizer().match_end(s), "ba"),
        "Robot.jacobian link": (lambda s: robot.jacobian(Q, s, [0.0, 0.0, 0.1]), robot.link_names[-1]),
        "Robot.from_urdf_string xml": (lambda s: repr(hrc.Robot.from_urdf_string(s)), xml),
    }


@pytest.mark.parametrize("name", sorted(_text_arguments()))
@pytest.mark.parametrize("value", [5, b"symmetric2", ["symmetric2"], True, 1.5],
                         ids=["int", "bytes", "list", "bool", "float"])
def test_str_arguments_refuse_other_types_with_an_hrc_error(name: str, value: object) -> None:
    call, _ = _text_arguments()[name]
    with pytest.raises(hrc.InvalidArgumentError, match=f"expected a str, got {type(value).__name__}") as err:
        call(value)
    _note_names(err, name.split()[-1])


@pytest.mark.parametrize("name", sorted(_text_arguments()))
def test_str_arguments_refuse_text_with_no_utf8_form(name: str) -> None:
    # 'a\udc80' is what bytes decoded with errors="surrogateescape" give: pyo3 raised its
    # UnicodeEncodeError
    call, _ = _text_arguments()[name]
    with pytest.raises(hrc.InvalidArgumentError, match="not valid UTF-8") as err:
        call("a\udc80")
    _note_names(err, name.split()[-1])


@pytest.mark.parametrize("name", sorted(_text_arguments()))
def test_str_arguments_read_a_str_subclass_as_its_text(name: str) -> None:
    call, good = _text_arguments()[name]
    assert _result(call(Text(good))) == _result(call(good))


def test_none_is_still_the_default_metric() -> None:
    a, b = [0.0, 1.0], [0.0, 1.0, 1.0]
    assert _result(hrc.dtw(a, b, metric=None)) == _result(hrc.dtw(a, b, metric="euclidean"))
    assert _result(hrc.OpenEndDtw(b, metric=None).push(1.0)) == _result(hrc.OpenEndDtw(b).push(1.0))


def test_unknown_names_keep_their_own_error() -> None:
    with pytest.raises(hrc.UnknownNameError, match="step pattern"):
        hrc.dtw([0.0], [0.0], step_pattern="symmetric3")
    with pytest.raises(hrc.UnknownNameError):
        hrc.PlanLibrary(LIBRARY)["zz"]


def test_membership_of_an_object_that_is_not_a_str_is_false() -> None:
    # pyo3 raised TypeError for `5 in library`; a dict answers False, and so does the library
    lib = hrc.PlanLibrary(LIBRARY)
    assert "ab" in lib and Text("ba") in lib
    assert "zz" not in lib
    for other in (5, None, b"ab", ("ab",), np.array(["ab"]), "a\udc80"):
        assert other not in lib, other


# ----------------------------------------------------------------------------- flags (bool)


def _flag_arguments() -> dict[str, Callable[[object], object]]:
    robot = lrmate200id7l()
    return {
        "dtw path": lambda f: hrc.dtw([0.0, 1.0, 2.0], [0.0, 2.0], path=f),
        "oedtw path": lambda f: hrc.oedtw([0.0, 1.0], [0.0, 1.0, 2.0], path=f),
        "SafetyController joint_limits": lambda f: hrc.SafetyController(robot, joint_limits=f).step(
            Q, Q, np.full(6, 0.5), _caps())[0],
    }


@pytest.mark.parametrize("name", sorted(_flag_arguments()))
@pytest.mark.parametrize("value", [1, 0, 1.0, "yes", None, np.array([True]), np.array(True), np.int64(1)],
                         ids=["1", "0", "1.0", "str", "None", "array(1,)", "array()", "np.int64"])
def test_flags_refuse_what_is_not_a_bool(name: str, value: object) -> None:
    """pyo3 raised TypeError; the Python side's flag() refuses these (a 0-d array too) as
    InvalidArgumentError."""
    with pytest.raises(hrc.InvalidArgumentError, match="expected True or False") as err:
        _flag_arguments()[name](value)
    _note_names(err, name.split()[-1])


@pytest.mark.parametrize("name", sorted(_flag_arguments()))
def test_flags_accept_python_and_numpy_bools_alike(name: str) -> None:
    call = _flag_arguments()[name]
    for flag in (True, False):
        assert _result(call(np.bool_(flag))) == _result(call(flag))


def test_the_path_flag_gives_the_path() -> None:
    assert hrc.dtw([0.0, 1.0], [0.0, 1.0], path=True).path is not None
    assert hrc.dtw([0.0, 1.0], [0.0, 1.0], path=np.False_).path is None


# ----------------------------------------------------------------------------- paths


class BytesPath:
    """An os.PathLike whose path is bytes: not a text path."""

    def __fspath__(self) -> bytes:
        return os.fsencode(str(lrmate200id7l_urdf()))


@pytest.mark.parametrize("value", [5, None, b"robot.urdf", BytesPath(), ["robot.urdf"]],
                         ids=["int", "None", "bytes", "bytes-PathLike", "list"])
def test_urdf_paths_refuse_what_is_not_a_text_path(value: object) -> None:
    with pytest.raises(hrc.FileReadError, match="expected a file path") as err:
        hrc.Robot.from_urdf(value)
    _note_names(err, "path")
    if value is not None:  # None is base_dir's "not given"
        with pytest.raises(hrc.FileReadError, match="expected a file path") as err:
            hrc.Robot.from_urdf_string("<robot/>", base_dir=value)
        _note_names(err, "base_dir")


def test_urdf_paths_accept_a_str_and_a_pathlike_alike(tmp_path: pathlib.Path) -> None:
    path = lrmate200id7l_urdf()
    want = repr(hrc.Robot.from_urdf(str(path)))
    assert repr(hrc.Robot.from_urdf(path)) == repr(hrc.Robot.from_urdf(Text(str(path)))) == want
    # a missing file is still a FileReadError saying which
    with pytest.raises(hrc.FileReadError, match="missing.urdf"):
        hrc.Robot.from_urdf(tmp_path / "missing.urdf")
    xml = path.read_text()
    assert repr(hrc.Robot.from_urdf_string(xml, base_dir=path.parent)) == repr(
        hrc.Robot.from_urdf_string(xml, base_dir=str(path.parent))) == want


# ----------------------------------------------------------------------------- hrc objects


def _object_arguments() -> dict[str, tuple[Callable[[object], object], Callable[[], object], str]]:
    """Every argument typed as an hrc class: a call taking it, a valid value, its class."""
    robot = lrmate200id7l()
    t = np.linspace(0.0, 1.0, 30)
    v = 0.3 * np.exp(-((np.log(t + 0.05) + 1.0) ** 2) / (2 * 0.3**2))
    model = hrc.SigmaLognormal.fit(t, np.stack([v, v, v], axis=1))

    def rls():
        r = hrc.RlsPaa(2, 1)
        r.update([1.0, 0.5], [0.2])
        return r

    phi, noise = [1.0, 0.5], [[0.01]]
    return {
        "PlanRecognizer library": (lambda o: hrc.PlanRecognizer(o).update(1),
                                   lambda: hrc.PlanLibrary(LIBRARY), "PlanLibrary"),
        "LognormalAdapter model": (lambda o: hrc.LognormalAdapter(o).final_time(0.5), lambda: model, "SigmaLognormal"),
        "SafetyController robot": (lambda o: repr(hrc.SafetyController(o)), lambda: robot, "Robot"),
        "MseePropagator.propagate rls": (lambda o: hrc.MseePropagator(2, 1).propagate(o, phi, noise), rls, "RlsPaa"),
        "MseePropagator.propagate_predict rls": (
            lambda o: hrc.MseePropagator(2, 1).propagate_predict(o, phi, noise, phi), rls, "RlsPaa"),
        "KroneckerMsee.propagate_predict rls": (
            lambda o: hrc.KroneckerMsee(2, 1).propagate_predict(o, phi, noise, phi), rls, "RlsPaa"),
        "Robot.distance capsules": (lambda o: robot.distance(Q, o).min, _caps, "Capsules"),
        "Robot.distances capsules": (lambda o: robot.distances(np.zeros((2, 6)), o), _caps, "Capsules"),
        "SafetyController.step capsules": (
            lambda o: hrc.SafetyController(robot).step(Q, Q, np.full(6, 0.5), o)[0], _caps, "Capsules"),
        "SafetyController.distance capsules": (
            lambda o: hrc.SafetyController(robot).distance(Q, o).min, _caps, "Capsules"),
    }


@pytest.mark.parametrize("name", sorted(_object_arguments()))
@pytest.mark.parametrize("other", ["None", "str", "dict", "another hrc class"])
def test_hrc_object_arguments_refuse_other_objects(name: str, other: str) -> None:
    call, _, cls = _object_arguments()[name]
    value = {"None": None, "str": cls, "dict": LIBRARY,
             "another hrc class": hrc.RlsPaa(2, 1) if cls != "RlsPaa" else _caps()}[other]
    with pytest.raises(hrc.InvalidArgumentError, match=f"expected an hrc.{cls}, got {type(value).__name__}") as err:
        call(value)
    _note_names(err, name.split()[-1])


@pytest.mark.parametrize("name", sorted(_object_arguments()))
def test_hrc_object_arguments_accept_their_class(name: str) -> None:
    call, good, _ = _object_arguments()[name]
    assert _result(call(good())) == _result(call(good()))


def test_horizon_capsules_are_checked_one_by_one() -> None:
    robot = lrmate200id7l()
    caps = [_caps(), _caps().inflated(0.1)]
    want = robot.horizon_distances(Q, caps)
    assert want.shape == (2,) and want[1] < want[0]
    assert robot.horizon_distances(Q, tuple(caps)).tobytes() == want.tobytes()
    for bad, got in ((None, "NoneType"), ("ab", "str"), (_caps(), "Capsules"),
                     ([caps[0], None], "NoneType at index 1"), ([caps[0], "x"], "str at index 1")):
        with pytest.raises(hrc.InvalidArgumentError, match=f"expected a sequence of hrc.Capsules, got {got}") as err:
            robot.horizon_distances(Q, bad)
        _note_names(err, "horizon")


def test_capsule_names_are_a_sequence_of_str() -> None:
    p0, p1, r = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]], [[0.0, 0.0, 1.0], [1.0, 0.0, 1.0]], [0.1, 0.1]
    assert hrc.Capsules(p0, p1, r, ["arm", "hand"]).names == hrc.Capsules(p0, p1, r, ("arm", Text("hand"))).names \
        == ["arm", "hand"]
    for bad, got in (("ab", "str"), (5, "int"), ([1, 2], "int at index 0"), (["arm", None], "NoneType at index 1"),
                     ([b"arm", b"hand"], "bytes")):
        with pytest.raises(hrc.InvalidArgumentError, match=f"expected a sequence of str, got {got}") as err:
            hrc.Capsules(p0, p1, r, bad)
        _note_names(err, "names")


# ----------------------------------------------------------------------------- number lists


def test_plan_prior_weights_are_real_numbers() -> None:
    # pyo3's list conversion read [True, False] as weights 1 and 0, and a dict value True as 1
    lib = hrc.PlanLibrary(LIBRARY)

    def posterior(prior):
        rec = hrc.PlanRecognizer(lib, prior=prior)
        return rec.update(2)

    want = posterior([0.25, 0.75])
    for same in ((0.25, 0.75), np.array([0.25, 0.75]), [np.float32(0.25), 0.75], {"ab": 0.25, "ba": 0.75},
                 {"ba": np.float64(0.75), "ab": 0.25}):
        assert posterior(same) == want, same
    assert posterior([1, 3]) == want  # weights are normalized; ints are numbers
    for bad, match in (([True, False], r"prior\[0\]: expected one real number, got bool"),
                       ({"ab": True, "ba": 1.0}, "prior: weight of 'ab': expected one real number, got bool"),
                       ({"ab": "0.5", "ba": 1.0}, "weight of 'ab': expected one real number, got str"),
                       ("ab", "expected a mapping .* got str"), (5, "expected a mapping .* got int")):
        with pytest.raises(hrc.ShapeError, match=match):
            posterior(bad)


def test_initial_guess_widths_are_an_array_of_real_numbers() -> None:
    t = np.linspace(0.0, 1.0, 40)
    v = 0.3 * np.exp(-((np.log(t + 0.05) + 1.0) ** 2) / (2 * 0.3**2))
    want = hrc.SigmaLognormal.initial_guesses(t, v, 1, [0.3, 0.5])
    assert want.shape == (2, 4)
    for same in ((0.3, 0.5), np.array([0.3, 0.5]), [np.float32(0.3), 0.5]):
        got = hrc.SigmaLognormal.initial_guesses(t, v, 1, same)
        np.testing.assert_allclose(got, want, rtol=1e-7)
    for bad, cls in ((["0.3"], hrc.ShapeError), ("0.3", hrc.ShapeError), ([[0.3]], hrc.ShapeError),
                     ([np.nan], hrc.NonFiniteError), ([0.3j], hrc.ShapeError)):
        with pytest.raises(cls) as err:
            hrc.SigmaLognormal.initial_guesses(t, v, 1, bad)
        assert "sigmas" in str(err.value) or any("'sigmas'" in n for n in getattr(err.value, "__notes__", []))
