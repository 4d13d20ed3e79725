"""bearstudy: the cylindrical roller bearing-pedestal model of Li et al. (N205M, 13 rollers),
jitted with Numba, with study pipelines that reproduce the paper."""

__version__ = "0.1.0"

from .io import ResultError, open_result, write_result  # noqa: E402
from .params import FIELDS, VARIANTS, ParameterError, Params  # noqa: E402
from .settings import SolverSettings  # noqa: E402
from .simulate import SimulationError, simulate  # noqa: E402

__all__ = ["FIELDS", "VARIANTS", "ParameterError", "Params", "ResultError", "SimulationError",
           "SolverSettings", "open_result", "simulate", "write_result", "__version__"]
