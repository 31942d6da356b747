"""The `dockctl` command (also `python -m dockctl`).

dockctl runs its cases in parallel processes, one batch each, so every BLAS library is held
to one thread before numpy loads: a BLAS thread pool per worker only competes with the other
workers for the cores, and the small matrices of a batch gain nothing from it. Set the
variables to override.
"""

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

from dockctl.cli import main  # noqa: E402 - after the thread limits, which numpy reads once

if __name__ == "__main__":
    main()
