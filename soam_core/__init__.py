"""soam_core: the Self-Organizing Adaptive Map (Piastra, 2009), compiled and verified.

Free of Qt and pyvista: the viewer (``soam_viewer``) only wraps it.
"""

from .io import InputError, load_input
from .model import SOAM, NotFittedError
from .params import PRESETS, ParameterError, SOAMParams, preset
from .runner import RunResult, finish, make_model, run
from .snapshot import Snapshot
from .sources import SHAPES, MeshSource, PointSetSource, ShapeSource, Source, make_shape
from .states import STATE_NAMES, UnitState
from .topology import Topology, analyse, homeomorphic

__all__ = [
    "SOAM", "SOAMParams", "PRESETS", "preset", "ParameterError", "NotFittedError",
    "Snapshot", "UnitState", "STATE_NAMES", "Source", "PointSetSource", "MeshSource",
    "ShapeSource", "SHAPES", "make_shape", "load_input", "InputError", "run", "finish",
    "make_model", "RunResult", "Topology", "analyse", "homeomorphic",
]
__version__ = "0.1.0"
