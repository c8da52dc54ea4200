"""clothfold: teach a dual-arm robot to fold cloth from human demonstrations.

A Rust core (:mod:`clothfold._core`) does the numeric work; this package holds the typed
Python API.
"""

from clothfold import exceptions, mocap, registration, trajectory
from clothfold._core import __version__
from clothfold.exceptions import ClothfoldError

__all__ = ["ClothfoldError", "__version__", "exceptions", "mocap", "registration", "trajectory"]
