"""Campaign files: models (models.py), loading and checks (load.py), expansion into cases
(cases.py). The names a caller needs are here."""

from dockctl.campaign.cases import (
    Case,
    Cases,
    case_count,
    case_index,
    case_seed,
    field_range,
)
from dockctl.campaign.load import Loaded, check_draws, from_source, load, validation_problems
from dockctl.campaign.models import (
    MAX_CASES,
    Campaign,
    Choice,
    Expect,
    MonteCarlo,
    Normal,
    TruncNormal,
    Uniform,
)
from dockctl.scenario import SCENARIO_LEAVES, get_path

__all__ = [
    "MAX_CASES",
    "SCENARIO_LEAVES",
    "Campaign",
    "Case",
    "Cases",
    "Choice",
    "Expect",
    "Loaded",
    "MonteCarlo",
    "Normal",
    "TruncNormal",
    "Uniform",
    "case_count",
    "case_index",
    "case_seed",
    "check_draws",
    "field_range",
    "from_source",
    "get_path",
    "load",
    "validation_problems",
]
