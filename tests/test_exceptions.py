"""The exception tree: importable from where users import, argument errors are ValueErrors."""

from __future__ import annotations

import numpy as np
import pytest

import clothfold
from clothfold import exceptions
from clothfold.registration import icp


def test_tree_is_rooted_and_exported() -> None:
    for name in exceptions.__all__:
        cls = getattr(exceptions, name)
        assert issubclass(cls, clothfold.ClothfoldError)
    for cls in (exceptions.ShapeError, exceptions.NonFiniteError, exceptions.DegenerateInputError):
        assert issubclass(cls, exceptions.InvalidArgumentError)
        assert issubclass(cls, ValueError)


def test_core_errors_arrive_as_the_python_classes() -> None:
    with pytest.raises(exceptions.NonFiniteError) as info:
        icp(np.full((5, 3), np.nan), np.zeros((5, 3)))
    assert info.value.argument == "source"
    assert "source" in str(info.value)
