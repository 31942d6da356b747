"""The command line's arguments and options, as named Annotated aliases: each command's
signature reads as its list of options."""

from __future__ import annotations

import enum
from pathlib import Path
from typing import Annotated

import typer

from dockctl.campaign.models import MAX_CASES
from dockctl.runner import AUTO_LOGS_UP_TO, MAX_LOGS
from dockctl.runner.batch import LOG_FORMATS, LOG_MODES, MAX_JOBS

JSON_HELP = "Print one JSON document on stdout instead, for scripts."
JsonOption = Annotated[bool, typer.Option("--json", help=JSON_HELP)]
LogFile = Annotated[Path, typer.Argument(metavar="LOG.mcap", help="A case's MCAP log.")]


LogMode = enum.Enum("LogMode", {m: m for m in LOG_MODES}, type=str)  # choices, completed
LogFormat = enum.Enum("LogFormat", {m: m for m in LOG_FORMATS}, type=str)
PlotFormat = enum.Enum("PlotFormat", {"png": "png", "svg": "svg"}, type=str)
Executor = enum.Enum("Executor", {"local": "local", "dask": "dask"}, type=str)
EstimateMethod = enum.Enum(
    "EstimateMethod",
    {"subset": "subset", "importance": "importance", "monte-carlo": "monte-carlo"},
    type=str,
)
LogsVia = enum.Enum("LogsVia", {m: m for m in ("auto", "worker", "scheduler")}, type=str)


def _seed_range(value: int | None) -> int | None:
    if value is not None and not 0 <= value < 2**63:
        raise typer.BadParameter(f"{value} is not in 0 to 2^63-1")
    return value


# run's arguments and options
Files = Annotated[
    list[Path] | None,
    typer.Argument(
        metavar="FILE",
        help="Campaign YAML files, each run into its own directory (optional with --failed-from).",
        show_default=False,
    ),
]
Output = Annotated[
    Path | None,
    typer.Option("-o", "--output", metavar="DIR", help="Output directory (one FILE)."),
]
JOBS_HELP = "Worker processes (default: all cores)."
Jobs = Annotated[
    int | None,
    typer.Option("-j", "--jobs", metavar="N", help=JOBS_HELP, min=1, max=MAX_JOBS),
]
LogsOption = Annotated[
    LogMode | None,
    typer.Option(
        help="MCAP logs of every case, of the failed ones, or none (default: all up to "
        f"{AUTO_LOGS_UP_TO} cases, failures above).",
        show_default=False,
    ),
]
MaxLogs = Annotated[
    int | None,
    typer.Option(
        metavar="N",
        min=0,
        help=f"With --logs failures: log the first N failed cases by index (default {MAX_LOGS}).",
        show_default=False,
    ),
]
FORMAT_HELP = "The logs' form: for Foxglove (the default), or ROS 2 bags (tf2, dockctl_msgs)."
LogFormatOption = Annotated[LogFormat | None, typer.Option(help=FORMAT_HELP, show_default=False)]
Seed = Annotated[
    int | None,
    typer.Option(
        metavar="N", help="Override the campaign seed (0 to 2^63-1).", callback=_seed_range
    ),
]
Sets = Annotated[
    list[str] | None,
    typer.Option(
        "--set",
        metavar="PATH=VALUE",
        help="Override a field for this run: a scenario field (current.speed=0.3) or a "
        "campaign field (seed=3, expect.min_success_rate=0.9); VALUE is YAML. Repeatable.",
        show_default=False,
    ),
]
Only = Annotated[
    list[str] | None,
    typer.Option(
        metavar="ID",
        help="Run only these cases: ids or their cNNNN prefix; repeatable, or comma-separated.",
        show_default=False,
    ),
]
FailedFrom = Annotated[
    Path | None,
    typer.Option(
        metavar="DIR",
        help="Rerun the failed cases of an earlier run with their seeds (its campaign.yaml "
        "unless FILE is given).",
        show_default=False,
    ),
]
Force = Annotated[bool, typer.Option("--force", help="Write into a non-empty output directory.")]
Resume = Annotated[
    bool,
    typer.Option("--resume", help="Continue the interrupted run in -o DIR: only missing cases."),
]
RetryErrors = Annotated[
    bool,
    typer.Option("--retry-errors", help="With --resume: run the cases in error again."),
]
Junit = Annotated[
    Path | None,
    typer.Option(
        metavar="FILE",
        help="Also write JUnit XML here: a test per case and per expectation.",
        show_default=False,
    ),
]
ExecutorOption = Annotated[
    Executor,
    typer.Option(help="Where the cases run: local processes, or a Dask cluster."),
]
Scheduler = Annotated[
    str | None,
    typer.Option(
        metavar="ADDRESS",
        help="With --executor dask: a running scheduler (tcp://host:8786); without, a "
        "local cluster of -j workers.",
        show_default=False,
    ),
]
LogsViaOption = Annotated[
    LogsVia,
    typer.Option(
        help="With --executor dask: workers write the logs into the run directory, or "
        "return them for dockctl to write; auto: workers write when they see it.",
    ),
]
NoReport = Annotated[
    bool, typer.Option("--no-report", help="Do not write report.html (the figures).")
]
Quiet = Annotated[bool, typer.Option("-q", "--quiet", help="Print nothing but problems.")]
VERBOSE_HELP = "Also the run's set-up, every batch and every case's row."
Verbose = Annotated[bool, typer.Option("-v", "--verbose", help=VERBOSE_HELP)]


# compare's arguments and options
EXIT_WORSE = 1  # compare --fail-if-worse, when B succeeds significantly less often than A
RunA = Annotated[Path, typer.Argument(metavar="DIR_A", help="A run directory: side A.")]
RunB = Annotated[
    Path | None,
    typer.Argument(metavar="DIR_B", help="Another run directory: side B (not with --axis)."),
]
CompareAxis = Annotated[
    str | None,
    typer.Option(
        metavar="PATH[=A,B]",
        help="Compare two values of DIR_A's swept parameter PATH (its two, or A and B).",
        show_default=False,
    ),
]
Paired = Annotated[bool, typer.Option("--paired", help="Refuse unless the cases pair up.")]
Unpaired = Annotated[bool, typer.Option("--unpaired", help="Two samples, even if they pair.")]
Alpha = Annotated[
    float,
    typer.Option(metavar="P", min=1e-9, max=0.5, help="Level of the success test for the verdict."),
]
HtmlPage = Annotated[
    Path | None,
    typer.Option(
        metavar="FILE", help="Write the comparison as an HTML page to FILE.", show_default=False
    ),
]
FailIfWorse = Annotated[
    bool,
    typer.Option(
        "--fail-if-worse", help=f"Exit {EXIT_WORSE} when B succeeds significantly less than A."
    ),
]


# boundary's arguments and options
CampaignFile = Annotated[Path, typer.Argument(metavar="FILE", help="A campaign file.")]
SearchAxis = Annotated[str, typer.Option(metavar="PATH", help="The numeric field to search along.")]
Over = Annotated[
    list[str] | None,
    typer.Option(
        metavar="PATH=V1,V2,...",
        help="Points of another field to search at (repeatable: their grid); default: the "
        "campaign's other swept fields.",
        show_default=False,
    ),
]
SearchRange = Annotated[
    str | None,
    typer.Option("--range", metavar="LO,HI", help="Default: the axis's swept values' span."),
]
Resolution = Annotated[
    float | None,
    typer.Option(metavar="R", help="Default: the sweep's step, or a 20th of the range."),
]
Levels = Annotated[str, typer.Option(metavar="L1,L2", help="Success probabilities.")]
Repeats = Annotated[int, typer.Option(metavar="N", min=1, help="Runs a batch at one value.")]
MaxRuns = Annotated[int, typer.Option(metavar="N", min=3, help="Runs a point at most.")]
BoundaryDir = Annotated[
    Path | None,
    typer.Option("-o", "--output", metavar="DIR", help="Write boundary.json and boundary.html."),
]


# estimate's options
MethodOption = Annotated[
    EstimateMethod,
    typer.Option("--method", help="Subset simulation, importance sampling, or plain Monte-Carlo."),
]
Samples = Annotated[
    int,
    typer.Option(
        metavar="N",
        min=10,
        max=MAX_CASES,
        help="Samples a level, and importance sampling's (monte-carlo: in all).",
    ),
]
P0 = Annotated[
    float,
    typer.Option(
        min=0.01, max=0.5, help="The share of a subset simulation's level seeding the next."
    ),
]
Pooled = Annotated[
    int | None,
    typer.Option(
        "--repeats",
        metavar="R",
        min=2,
        help="R independent searches pooled: their mean, its interval from their spread.",
        show_default=False,
    ),
]
