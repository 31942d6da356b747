"""The console entry point and the error boundary: user mistakes exit 2 with a message, bugs
exit 3 (DOCKCTL_DEBUG=1 shows their traceback), an interruption 130."""

from __future__ import annotations

import atexit
import contextlib
import os
import sys
import threading

import typer

from dockctl.cli import (
    boundary,
    camera,
    campaign,
    compare,
    controllers,
    estimate,
    logs,
    report,
    run,
    vehicle,
)
from dockctl.cli.app import Command, app
from dockctl.cli.console import EXIT_INPUT, EXIT_INTERNAL, EXIT_INTERRUPTED, err
from dockctl.errors import CaseError, DockctlError, ScenarioError

# the commands, in the order of their help
for _command in (
    campaign.validate,
    campaign.schema,
    campaign.cases,
    campaign.examples,
    run.run,
    logs.inspect,
    logs.plot,
    report.report,
    compare.compare,
    boundary.boundary,
    estimate.estimate,
    controllers.controllers,
    controllers.check_controller,
    vehicle.vehicle,
    camera.calibrate_camera,
):
    app.command(cls=Command)(_command)


def main() -> None:
    """Console entry point: the exit code of the command line's arguments."""
    code = invoke()
    if code == EXIT_INTERRUPTED:
        _interrupted_exit()
    _exit(code)


def invoke(args: list[str] | None = None) -> int:
    """Run the command line (sys.argv's arguments by default) and return its exit code, every
    problem printed: user mistakes 2 with a message, bugs 3, an interruption 130."""
    argv = sys.argv[1:] if args is None else list(args)
    for k, a in enumerate(argv):
        if a == "" or (a.startswith("--") and a.endswith("=")):
            after = f" after {argv[k - 1]}" if a == "" and k else f" in {a}" if a else ""
            err.print(
                f"an empty argument{after}: name a file, a directory or a value", markup=False
            )
            return EXIT_INPUT
    try:
        command = typer.main.get_command(app)
        return command.main(args=argv, prog_name="dockctl", standalone_mode=False) or 0
    except typer.TyperException as exc:  # a usage error: one line, the usage a --help away
        ctx = getattr(exc, "ctx", None)
        message = exc.format_message().replace("Value error, ", "")  # typer's choice check
        if ctx is not None and message == ctx.get_help():  # no arguments: the help
            err.print(message, markup=False)
        else:
            hint = f" (see {ctx.command_path} --help)" if ctx is not None else ""
            err.print(f"{message}{hint}", markup=False)
        return EXIT_INPUT
    except (typer.Abort, KeyboardInterrupt):
        return EXIT_INTERRUPTED
    except ScenarioError as exc:  # every problem of the input, one line each
        for line in exc.problems:
            err.print(line, markup=False)
        return EXIT_INPUT
    except CaseError as exc:
        err.print(str(exc), markup=False)
        return EXIT_INTERNAL
    except DockctlError as exc:
        err.print(str(exc), markup=False)
        return EXIT_INPUT
    except Exception as exc:  # noqa: BLE001 - the boundary: a bug, reported briefly
        if _caused_by_interrupt(exc):  # a Ctrl-C inside an extension's import
            return EXIT_INTERRUPTED
        if os.environ.get("DOCKCTL_DEBUG"):
            raise
        err.print(
            f"internal error: {type(exc).__name__}: {exc} (DOCKCTL_DEBUG=1 shows the traceback)",
            markup=False,
        )
        return EXIT_INTERNAL


def _caused_by_interrupt(exc: BaseException | None) -> bool:
    while exc is not None:
        if isinstance(exc, KeyboardInterrupt):
            return True
        exc = exc.__cause__ or exc.__context__
    return False


def _exit(code: int) -> None:
    """End the process with code once the exit handlers have run and the output is flushed,
    without Python's own finalisation: tearing down the modules of numba, LLVM and
    matplotlib takes 0.3 s, a sixth of a one-mission run, and every file is closed by then.
    A thread still running (none should) gets the ordinary exit, which waits for it."""
    others = [t for t in threading.enumerate() if t is not threading.current_thread()]
    if any(not t.daemon for t in others):
        sys.exit(code)
    atexit._run_exitfuncs()  # multiprocessing's and dask's clean-up, as at a normal exit
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(Exception):
            stream.flush()
    os._exit(code)


def _interrupted_exit() -> None:
    """Exit 130 at once. A KeyboardInterrupt raised inside an extension module's import
    leaves Python 3.11 to end itself by SIGINT at its exit, and the code would be lost."""
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(Exception):
            stream.flush()
    os._exit(EXIT_INTERRUPTED)
