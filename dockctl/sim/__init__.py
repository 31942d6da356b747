"""sim: the simulation, model.md in code.

core/ is what numba compiles: the records (core.layout), the mission's loop (core.loop) and
the phases, plant, laws, camera and navigation filter it calls, importing only numpy, numba,
itself and dockctl.limits. Around it, in plain Python: the packed per-case constants (pack,
parts, nominal), the loop driven from Python with its noise and its controller's hooks
(mission, navigation, plugins), and what a case gives back (result, and row: its summary
row). May import campaign only. Only the modules that simulate import numba: a process that
only reads campaigns or writes summaries never loads it."""
