"""The integrators' frozen settings objects: the same run as the name with keyword arguments,
bad settings refused naming the field."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from clothfold.exceptions import InvalidArgumentError
from clothfold.sim import Cloth, Grasp, ImplicitEuler, ProjectiveDynamics, Scene, SymplecticEuler, Xpbd, simulate


def _run(**how: object) -> np.ndarray:
    cloth = Cloth.grid(0.3, 0.3, 6, 6, mass=0.02, origin=(0, 0, 0.5))
    hold = [Grasp([0, 5], cloth.positions[[0, 5]][None])]
    return simulate(cloth, Scene(), hold, duration=0.1, record=("positions",), **how).positions  # type: ignore[arg-type, return-value]


@pytest.mark.parametrize(
    ("settings", "keywords"),
    [
        (Xpbd(long_range_attachments=False), {"integrator": "xpbd", "long_range_attachments": False}),
        (SymplecticEuler(), {"integrator": "symplectic_euler"}),
        (ProjectiveDynamics(iterations=3), {"integrator": "pd", "iterations": 3}),
        (
            ImplicitEuler(cg_tolerance=1e-5, cg_max_iterations=7),
            {"integrator": "implicit", "cg_tolerance": 1e-5, "cg_max_iterations": 7},
        ),
    ],
)
def test_a_settings_object_runs_as_its_name_and_keywords(settings: object, keywords: dict[str, object]) -> None:
    assert np.array_equal(_run(integrator=settings), _run(**keywords))


def test_the_settings_matter() -> None:
    assert not np.array_equal(
        _run(integrator=ProjectiveDynamics(iterations=1)), _run(integrator=ProjectiveDynamics(iterations=20))
    )


def test_settings_are_frozen() -> None:
    with pytest.raises(dataclasses.FrozenInstanceError):
        ProjectiveDynamics().iterations = 3  # type: ignore[misc]


@pytest.mark.parametrize(
    ("make", "argument"),
    [
        (lambda: ProjectiveDynamics(iterations=0), "iterations"),
        (lambda: ProjectiveDynamics(iterations=True), "iterations"),
        (lambda: ImplicitEuler(cg_max_iterations=1.5), "cg_max_iterations"),  # type: ignore[arg-type]
        (lambda: ImplicitEuler(cg_tolerance="x"), "cg_tolerance"),  # type: ignore[arg-type]
        (lambda: Xpbd(long_range_attachments=1), "long_range_attachments"),  # type: ignore[arg-type]
    ],
)
def test_bad_settings_are_refused(make: object, argument: str) -> None:
    with pytest.raises(InvalidArgumentError, match=argument) as info:
        make()  # type: ignore[operator]
    assert info.value.argument == argument


def test_the_core_checks_the_ranges() -> None:
    with pytest.raises(InvalidArgumentError, match="cg_tolerance"):
        _run(integrator=ImplicitEuler(cg_tolerance=-1.0))


def test_an_unknown_integrator_is_refused() -> None:
    with pytest.raises(InvalidArgumentError, match="integrator"):
        _run(integrator="verlet")
