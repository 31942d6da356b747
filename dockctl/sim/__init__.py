"""sim: the simulation core, model.md in code.

Owns the reduced models of the vehicle (vehicle; its data file is campaign.vehicle's), the
packed per-case constants (pack, layout), the compiled mission loop (mission and the phases,
plant, laws, camera and navigation it calls, compiled by numba through sim.jit), and what a
case gives back (result, and row: its summary row). May import campaign only. Only the
modules that simulate import numba: a process that only reads campaigns or writes summaries
never loads it."""
