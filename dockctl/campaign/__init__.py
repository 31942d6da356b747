"""campaign: what a user writes, validated, and the cases it expands into.

Owns the scenario (scenario: every field, unit and default, with its sections in base, sensors,
camera, control, propulsion and faults), the vehicle as a data file (vehicle), fields by dotted
path (paths), safe YAML with positions (yamlsrc), the campaign models (models), loading with
located errors and --set (load), expansion into cases (cases, with the Monte-Carlo draws in
draws and the noise seeds in seeds) and the JSON Schema (schema). Imports nothing of dockctl
but errors and fsutil; the names a caller needs are here."""

from dockctl.campaign.cases import (
    Case,
    Cases,
    case_count,
    case_index,
    case_seed,
    field_range,
)
from dockctl.campaign.load import Loaded, check_draws, from_source, load
from dockctl.campaign.located import validation_problems
from dockctl.campaign.models import (
    MAX_CASES,
    Campaign,
    Choice,
    Expect,
    MonteCarlo,
    Normal,
    TruncNormal,
    Uniform,
    Until,
)
from dockctl.campaign.paths import SCENARIO_LEAVES, get_path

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
    "Until",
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
