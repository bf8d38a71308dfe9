"""chuteflow: discrete-element simulation of granular chute flows (Walton 1993 and beyond)."""

from . import _kernel_cache

_kernel_cache.configure()  # before any module defines a kernel

from .config import Config  # noqa: E402
from .errors import ChuteflowError, ConfigError  # noqa: E402
from .simulation import Simulation  # noqa: E402

__version__ = "0.1.0"

__all__ = ["Config", "ChuteflowError", "ConfigError", "Simulation", "__version__"]
