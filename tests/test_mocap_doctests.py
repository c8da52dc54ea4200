"""The examples in the mocap and trajectory docstrings run and print what they show."""

from __future__ import annotations

import doctest
import importlib

import pytest


@pytest.mark.parametrize(
    "name", ["clothfold.mocap.clean", "clothfold.mocap.labelled", "clothfold.mocap.recording", "clothfold.trajectory"]
)
def test_docstring_examples(name: str) -> None:
    result = doctest.testmod(importlib.import_module(name))
    assert result.attempted > 0 and result.failed == 0
