"""dockctl calibrate-camera: the point model fitted to what OpenCV's detector finds in rendered
frames of a fiducial pattern (vision.calibrate, model.md sec. 6.4)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer
import yaml

from dockctl.cli.console import out
from dockctl.cli.options import JsonOption
from dockctl.errors import ScenarioError


def calibrate_camera(
    pattern: Annotated[
        str, typer.Argument(help="A shipped fiducial pattern (dockctl/patterns/).")
    ] = "aruco_nested",
    frames: Annotated[
        int, typer.Option("--frames", min=1, max=100, help="Frames a cell of the grid.")
    ] = 2,
    output: Annotated[
        Path | None,
        typer.Option("-o", "--output", help="Write the calibration block (YAML) to this file."),
    ] = None,
    as_json: JsonOption = False,
) -> None:
    """Render a fiducial pattern over a grid of height, offset, tilt, water and lamp with the
    default camera, read each frame with OpenCV's detector, and fit the point model to what
    it found: the share of markers found by apparent side and contrast, and the corners'
    pixel noise. Prints the pixels' share beside the calibrated and uncalibrated point
    model's, by height and water; the block goes under `calibration:` in the pattern file."""
    from dockctl.campaign import markers
    from dockctl.campaign.camera import Camera, focal_length

    if pattern not in markers.shipped_names():
        names = ", ".join(markers.shipped_names())
        raise ScenarioError([f"calibrate-camera: no such pattern {pattern!r} (shipped: {names})"])
    cam = Camera()
    from dockctl.vision import calibrate, render

    view = render.Camera(cam.width_px, cam.height_px, focal_length(cam.width_px, cam.hfov_deg))
    doc = calibrate.calibration(markers.layout(pattern), cam.render, view, frames)
    text = yaml.safe_dump({"calibration": doc["calibration"]}, sort_keys=False, width=100)
    if output is not None:
        output.write_text(text, "utf-8")
    if as_json:
        typer.echo(json.dumps(doc, indent=1))
        return
    out.print("height  water  in view  pixels  calibrated  uncalibrated", markup=False)
    for r in doc["agreement"]:
        out.print(
            f"{r['height_m']:5.1f} m {r['attenuation_per_m']:4.2f}/m {r['in_view']:7d}  "
            f"{r['pixels']:5.2f}  {r['calibrated']:9.2f}  {r['uncalibrated']:11.2f}",
            markup=False,
        )
    shares = ", ".join(f"lamp {k:g}: {v:.2f}" for k, v in doc["lamps"].items())
    out.print(f"markers found in view, by lamp: {shares}", markup=False)
    noise = ", ".join(f"{k}: {v:.2f} px" for k, v in doc["noise_by_gain"].items())
    out.print(f"corners' median error by the contrast model's gain 1/C: {noise}", markup=False)
    typer.echo(text.rstrip())
