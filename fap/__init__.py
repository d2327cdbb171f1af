"""MPEG-4 Facial Animation Parameters: the table, units, frames, sequences and their file formats."""

from .conformation import Conformation
from .errors import FapError, FapFormatError, FapValueError, FapWarning
from .fapu import AU, FAPU
from .feature_points import FEATURE_POINTS, FeaturePoint, feature_point
from .frame import Expression, FapSequence, Frame, SourceInfo, Viseme
from .io import read, write
from .table import FAPS, GROUPS, LEFT_RIGHT_PAIRS, NUM_FAPS, FapSpec, fap

__version__ = "0.1.0"

__all__ = [
    "AU",
    "FAPS",
    "FAPU",
    "FEATURE_POINTS",
    "GROUPS",
    "LEFT_RIGHT_PAIRS",
    "NUM_FAPS",
    "Conformation",
    "Expression",
    "FapError",
    "FapFormatError",
    "FapSequence",
    "FapSpec",
    "FapValueError",
    "FapWarning",
    "FeaturePoint",
    "Frame",
    "SourceInfo",
    "Viseme",
    "fap",
    "feature_point",
    "read",
    "write",
]
