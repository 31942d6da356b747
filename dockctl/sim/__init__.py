"""The simulation core: packed per-case constants (pack, layout) and the compiled mission loop
(mission and the modules it calls, compiled by numba through sim.jit). Only the modules that
simulate import numba: a process that only reads campaigns or writes summaries never loads
it."""
