"""core: what numba compiles, and the records it works on (model.md in code).

Every module here imports only numpy, numba, this package and dockctl.limits, so that the
cache stamp of the compiled code (jit) is the hash of these files and limits alone: an edit
elsewhere in dockctl never recompiles the core (tests/test_layout.py checks both)."""
