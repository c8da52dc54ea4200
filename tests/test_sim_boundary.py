"""The typed native boundary of the simulator: frozen descriptions in, a frozen output out, and
the scene's argument checks (shared with the package in ``clothfold._checks``)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from clothfold import _core
from clothfold._checks import bounded, finite_array
from clothfold.exceptions import InvalidArgumentError, NonFiniteError, ShapeError
from clothfold.sim import Air, Cloth, Grasp, Obstacle, Scene, Table, simulate


def _run() -> tuple[_core.ClothSpec, _core.SceneSpec, list[_core.GraspSpec], _core.SimOptions]:
    cloth = Cloth.grid(0.3, 0.3, 4, 4, origin=(0.0, 0.0, 0.5))
    scene = Scene(table=Table(top=0.0), air=Air())
    hold = Grasp([0], cloth.positions[[0]])
    options = _core.SimOptions(
        0.05, 120.0, 4, "xpbd", 0.0, 100.0, cloth.markers.triangles, cloth.markers.weights, True, False
    )
    return cloth.spec(), scene.spec(), [hold.spec()], options


def test_native_classes_live_in_clothfold_core_and_are_frozen() -> None:
    out = _core.simulate(*_run())
    for obj in (out, *_run()[:2]):
        assert type(obj).__module__ == "clothfold._core"
    with pytest.raises(AttributeError):
        out.substeps = 0  # type: ignore[misc]
    assert out.positions is not None and out.velocities is None
    assert out.markers.shape == (7, 28, 3) and out.positions.shape == (7, 16, 3)
    assert out.final_positions.shape == out.final_velocities.shape == (16, 3)
    assert isinstance(out.substeps, int) and out.substeps == 6 * 4
    assert np.array_equal(out.positions[-1], out.final_positions)


def test_the_output_matches_the_python_result() -> None:
    cloth, scene, grasps, options = _run()
    native = _core.simulate(cloth, scene, grasps, options)
    again = _core.simulate_many([(cloth, scene, grasps, options)])[0]
    assert np.array_equal(native.markers, again.markers)
    c = Cloth.grid(0.3, 0.3, 4, 4, origin=(0.0, 0.0, 0.5))
    result = simulate(
        c, Scene(table=Table(top=0.0), air=Air()), [Grasp([0], c.positions[[0]])], duration=0.05, substeps=4
    )
    assert np.array_equal(result.markers, native.markers)
    assert result.stats.max_strain == native.max_strain


def test_an_untyped_dict_is_refused() -> None:
    with pytest.raises(TypeError):
        _core.simulate({"cloth": {}}, None, [], None)  # type: ignore[arg-type]


def test_bad_native_arrays_name_the_argument() -> None:
    v = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    with pytest.raises(InvalidArgumentError) as e:
        _core.ClothSpec(v.astype(np.float32), np.array([[0, 1, 2]]), 0.2, 1.0, 1.0, 0.0, 0.0, 0.001)  # type: ignore[arg-type]
    assert e.value.argument == "vertices"
    with pytest.raises(InvalidArgumentError) as e:
        _core.ClothSpec(v, np.array([[0, 1, 2]]), 0.2, 1.0, 1.0, 0.0, 0.0, 0.001, (-1, 3))
    assert e.value.argument == "grid"
    poses = np.array([[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]])
    with pytest.raises(InvalidArgumentError) as e:
        _core.ObstacleSpec("cone", poses, 0.5, [0.1])
    assert e.value.argument == "kind"
    with pytest.raises(ShapeError) as e:
        _core.ObstacleSpec("box", poses, 0.5, [0.1])
    assert e.value.argument == "size"
    with pytest.raises(InvalidArgumentError) as e:
        _core.ObstacleSpec("convex_hull", poses, 0.5, [])
    assert e.value.argument == "points"
    with pytest.raises(InvalidArgumentError) as e:
        _core.SimOptions(0.1, 120.0, 1, "rk4", 0.0, 100.0, np.zeros(0, np.int64), np.zeros((0, 3)), False, False)
    assert e.value.argument == "integrator"
    with pytest.raises(InvalidArgumentError) as e:
        _core.SimOptions(0.1, 120.0, -2, "xpbd", 0.0, 100.0, np.zeros(0, np.int64), np.zeros((0, 3)), False, False)
    assert e.value.argument == "substeps"


def test_springs_come_from_the_native_cloth() -> None:
    c = Cloth.grid(0.3, 0.3, 4, 4)
    s = c.spec().springs()
    assert s["pairs"].shape == (s["rest"].shape[0], 2) and s["mass"].shape == (16,)
    assert math.isclose(float(s["mass"].sum()), c.mass)
    assert c.spec() is c.spec()  # built once per cloth


def test_scene_checks_keep_their_messages() -> None:
    with pytest.raises(InvalidArgumentError, match=r"^friction: must be finite and >= 0.0, got -1$"):
        Table(friction=-1)
    with pytest.raises(InvalidArgumentError, match=r"^top: must be a number, got 'high'$"):
        Table(top="high")  # type: ignore[arg-type]
    with pytest.raises(InvalidArgumentError, match=r"^size: must be finite and > 0, got 0$"):
        Obstacle("sphere", poses=np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]), size=(0,))
    with pytest.raises(ShapeError, match=r"^gravity: expected shape \(3,\), got \(2,\)$"):
        Scene(gravity=(0.0, 1.0))  # type: ignore[arg-type]
    with pytest.raises(NonFiniteError, match=r"^velocity: non-finite value$"):
        Air(velocity=(0.0, math.inf, 0.0))


@given(st.floats(allow_nan=True, allow_infinity=True), st.floats(-10, 10) | st.none(), st.booleans())
def test_bounded_accepts_exactly_the_finite_values_in_range(x: float, minimum: float | None, positive: bool) -> None:
    ok = math.isfinite(x) and (minimum is None or x >= minimum) and (not positive or x > 0)
    if ok:
        assert bounded("x", x, minimum=minimum, positive=positive) == x
    else:
        with pytest.raises(InvalidArgumentError, match=r"^x: must be finite and "):
            bounded("x", x, minimum=minimum, positive=positive)


@given(st.lists(st.floats(allow_nan=True, allow_infinity=True), min_size=1, max_size=6))
def test_finite_array_is_read_only_and_refuses_non_finite(values: list[float]) -> None:
    if all(math.isfinite(v) for v in values):
        a = finite_array("a", values, (None,), "(n,)")
        assert not a.flags.writeable and a.tolist() == values
    else:
        with pytest.raises(NonFiniteError):
            finite_array("a", values, (None,), "(n,)")
