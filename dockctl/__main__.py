"""The `dockctl` command (also `python -m dockctl`).

dockctl runs its cases in parallel processes, one batch each, so every BLAS library is held
to one thread before numpy loads: a BLAS thread pool per worker only competes with the other
workers for the cores, and the small matrices of a batch gain nothing from it. Set the
variables to override.
"""

import os
import signal
import sys
import threading

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")


def _quit(signum: int, frame: object) -> None:
    os._exit(130)  # nothing is written yet, and a KeyboardInterrupt inside an import can
    # still end Python with a traceback or killed by the signal


def _interrupt(signum: int, frame: object) -> None:
    raise KeyboardInterrupt


def _reraise_lost_interrupt(unraisable: object) -> None:
    """A Ctrl-C whose KeyboardInterrupt lands in a weakref callback or a __del__ (an import's
    module-lock callback, say) cannot propagate: Python prints "Exception ignored" and goes
    on, and the request would be lost. The signal is sent again a moment later, from a
    thread, to be handled once the callback has returned (a handler run now would land here
    again)."""
    if isinstance(getattr(unraisable, "exc_value", None), KeyboardInterrupt):
        threading.Timer(0.05, os.kill, (os.getpid(), signal.SIGINT)).start()
        return
    sys.__unraisablehook__(unraisable)


def main() -> None:
    """The console entry point. Loading the CLI imports numpy, pydantic and the compiled core
    (a third of a second or more): a Ctrl-C or SIGTERM meanwhile ends the command quietly with
    130. After it, SIGTERM is a Ctrl-C too (a run counts either as a request to stop)."""
    sys.unraisablehook = _reraise_lost_interrupt
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, _quit)
    if sys.argv[1:2] == ["run"]:
        from dockctl.runner import worker

        worker.start()  # its first worker loads the core while the CLI loads
    from dockctl.cli.main import main as cli_main  # after the thread limits: numpy reads them

    signal.signal(signal.SIGINT, signal.default_int_handler)
    signal.signal(signal.SIGTERM, _interrupt)
    cli_main()


if __name__ == "__main__":
    main()
