"""search: the commands that choose their own cases as they go, outside a run directory.

Owns `dockctl boundary`'s sequential search for the success levels' crossings (boundary),
`dockctl estimate`'s rare-failure estimates (rare: subset simulation, importance sampling,
plain Monte-Carlo) and the pool of worker processes both run their cases on (runs). May
import campaign, sim, report and runner (its worker start); nothing of api or cli."""
