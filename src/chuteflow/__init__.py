"""chuteflow: discrete-element simulation of granular chute flows (Walton 1993 and beyond)."""

from .config import Config
from .errors import ChuteflowError, ConfigError
from .simulation import Simulation

__version__ = "0.1.0"

__all__ = ["Config", "ChuteflowError", "ConfigError", "Simulation", "__version__"]
