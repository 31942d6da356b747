"""Reading a case's log back: checked whole first (CRCs, bounds), then its channels, metadata
and attachments (inspect) or its plot channels as arrays (read_series, for dockctl plot)."""

from __future__ import annotations

import contextlib
import json
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
from mcap.reader import make_reader

from dockctl.campaign.paths import nested
from dockctl.errors import LogError
from dockctl.fsutil import RefusedError, open_regular
from dockctl.logs import mcap
from dockctl.logs.channels import CUSTOM, EPOCH_NS, cdr_dtype
from dockctl.sim.row import row_problem


@contextlib.contextmanager
def _reading(path: Path) -> Iterator[Any]:
    """An MCAP reader of path, checked whole first (mcap.verify: CRCs, bounds); every way
    the file can be bad becomes a LogError naming it."""
    try:
        with open_regular(path) as f:
            if f.read(len(mcap.MAGIC)) != mcap.MAGIC:
                raise LogError(f"{path}: not an MCAP file (it does not begin with MCAP's magic)")
            try:
                mcap.verify(f)
            except ValueError as exc:
                raise LogError(f"{path}: damaged MCAP file ({exc})") from None
            f.seek(0)
            yield make_reader(f, validate_crcs=True)
    except FileNotFoundError:
        raise LogError(f"{path}: no such file") from None
    except RefusedError as exc:
        raise LogError(str(exc)) from None
    except LogError:
        raise
    except Exception as exc:  # noqa: BLE001 - any decoding problem means a bad file
        raise LogError(f"{path}: not a readable MCAP file ({type(exc).__name__}: {exc})") from None


def inspect(path: Path) -> dict[str, Any]:
    """Channels (topic, schema, message count, first and last time), metadata and attachments."""
    with _reading(path) as reader:
        summary = reader.get_summary()
        if summary is None or summary.statistics is None:
            raise LogError(f"{path}: no summary section (an unfinished file?)")
        stats = summary.statistics
        first: dict[int, int] = {}
        last: dict[int, int] = {}
        for _, channel, message in reader.iter_messages():
            first.setdefault(channel.id, message.log_time)
            last[channel.id] = message.log_time
        channels = [
            {
                "topic": c.topic,
                "schema": summary.schemas[c.schema_id].name,
                "messages": stats.channel_message_counts.get(c.id, 0),
                "start_s": (first.get(c.id, EPOCH_NS) - EPOCH_NS) / 1e9,
                "end_s": (last.get(c.id, EPOCH_NS) - EPOCH_NS) / 1e9,
            }
            for c in sorted(summary.channels.values(), key=lambda c: c.topic)
        ]
        metadata = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
        attachments = {a.name: a.data for a in reader.iter_attachments()}
    _check_outcome(path, metadata.get("outcome"))
    return {
        "messages": stats.message_count,
        "channels": channels,
        "metadata": metadata,
        "attachments": attachments,
    }


def read_series(path: Path) -> tuple[dict[str, dict[str, np.ndarray]], dict[str, Any]]:
    """The custom channels of a log as arrays ({topic: {field: values}}, with "t") and its
    scenario (from the metadata), for plotting a case from its log alone."""
    with _reading(path) as reader:
        data: dict[str, list[bytes]] = {t: [] for t in CUSTOM}
        for _, channel, message in reader.iter_messages(topics=list(CUSTOM)):
            data[channel.topic].append(message.data)
        metadata = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
    series = {}
    for topic, messages in data.items():
        dtype = cdr_dtype(topic)
        if any(len(m) != dtype.itemsize for m in messages):
            raise LogError(f"{path}: {topic} holds messages that are not its schema's size")
        a = np.frombuffer(b"".join(messages), dtype=dtype)
        series[topic] = {k: a[k].astype(float) for k in a.dtype.names if k != "cdr_header"}
    scenario = _parsed(path, "scenario", metadata.get("scenario", {}))
    platform = scenario.get("platform", {})
    if not isinstance(platform, dict) or not all(
        type(platform.get(k, 0.0)) in (int, float) for k in ("x", "y", "depth_m")
    ):
        raise LogError(f"{path}: its scenario metadata's platform is not x, y and depth_m")
    return series, scenario


def _parsed(path: Path, name: str, flat: dict[str, str]) -> dict[str, Any]:
    """A metadata record written as dotted keys of JSON values, nested again."""
    try:
        return nested({k: json.loads(v) for k, v in flat.items()})
    except (ValueError, RecursionError):
        raise LogError(f"{path}: its {name} metadata is not JSON values") from None
    except AttributeError:  # a key both a value and a section
        raise LogError(f"{path}: its {name} metadata's keys overlap") from None


def _check_outcome(path: Path, flat: dict[str, str] | None) -> None:
    """A log's outcome metadata is a case's summary row (less where its log is)."""
    if flat is None:
        return
    outcome = _parsed(path, "outcome", flat)
    why = row_problem({**outcome, "params": {}, "log": None, "log_error": None})
    if why is not None:
        raise LogError(f"{path}: its outcome metadata is not a case's outcome ({why})")
