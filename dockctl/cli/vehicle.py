"""dockctl vehicle: what a vehicle file implies (campaign.vehicle_numbers), checked first as
a campaign's vehicle file is (every problem located in it, exit 2)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated, Any

import typer

from dockctl.cli.console import out
from dockctl.cli.options import JsonOption


def vehicle(
    file: Annotated[
        str,
        typer.Argument(metavar="FILE", help="A vehicle file, or a shipped vehicle's name."),
    ],
    as_json: JsonOption = False,
) -> None:
    """Check a vehicle file and print what it implies: U_crit (R1), the roll and pitch
    natural periods, each axis's thrust envelope and top speed."""
    from dockctl.campaign.vehicle import is_shipped, vehicle_model
    from dockctl.campaign.vehicle_numbers import derived

    ref = file if is_shipped(file) else str(Path(file).resolve())
    doc = derived(vehicle_model(ref))
    if as_json:
        typer.echo(json.dumps(doc, indent=1))
        return
    for line in lines(doc):
        out.print(line, markup=False)


_UNIT = {"surge": ("N", "m/s"), "heave": ("N", "m/s"), "roll": ("N m", ""), "yaw": ("N m", "rad/s")}


def lines(doc: dict[str, Any]) -> list[str]:
    """The derived numbers as the terminal says them."""
    roll, pitch = doc["natural"]["roll"], doc["natural"]["pitch"]
    out_ = [
        f"{doc['name']}: {doc['source']}",
        f"U_crit (R1, where the Munk moment outgrows the restoring one): "
        f"{doc['u_crit_mps']:.3f} m/s",
        f"natural period: roll {roll['period_s']:.2f} s (damping ratio "
        f"{roll['damping_ratio']:.2f}), pitch {pitch['period_s']:.2f} s "
        f"({pitch['damping_ratio']:.2f})",
        "axis   ideal bound   thrusters forward / reverse   top speed: ideal; thrusters",
    ]
    for axis, a in doc["axes"].items():
        force, speed = _UNIT[axis]
        plus, minus = a["thrusters"]
        row = (
            f"{axis:<6} {a['ideal_bound']:>6.1f} {force:<4}   "
            f"{plus:>6.1f} / {minus:<6.1f} {force:<4}          "
        )
        if "top_speed" in a:
            t = a["top_speed"]
            tp, tm = t["thrusters"]
            row += f"{t['ideal']:.2f} {speed}; {tp:.2f} / {tm:.2f} {speed}"
        else:
            row += "- (the restoring moment holds it)"
        out_.append(row.rstrip())
    for axis, h in doc.get("held", {}).items():
        unit = "N" if axis == "sway" else "N m"
        plus, minus = h["thrusters"]
        out_.append(
            f"{axis:<6} {h['bound']:>6.1f} {unit:<4}   {plus:>6.1f} / {minus:<6.1f} {unit:<4}"
            "          held beside the laws (R17)"
        )
    out_.append("top speeds where the damping D u + D_q u |u| takes the whole force")
    return out_
