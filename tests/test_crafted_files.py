"""Files crafted to break dockctl (a run directory's state, a summary, a log): each is refused
with a located exit 2, and nothing in them reaches a report unescaped or a reader unbounded."""

from __future__ import annotations

import json
import shutil

import lz4.frame
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from commands import (
    QUICK,
    cases,
    copied_run,
    dockctl,
    edited_table,
    finished_run,
    one_chunk_log,
)
from mcap.reader import make_reader
from mcap.writer import CompressionType, Writer

from dockctl.report.table import Table
from dockctl.rundir import TABLE


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    """A finished QUICK run with every case logged (no report: the tests draw theirs), and its
    campaign file."""
    return finished_run(tmp_path_factory.mktemp("finished"), QUICK, "--logs", "all", "--no-report")


def _edited_summary(d, edit):
    s = json.loads((d / "summary.json").read_text())
    edit(s)
    (d / "summary.json").write_text(json.dumps(s))


# --- item 7: no injection in report.html ------------------------------------------------------


@pytest.mark.slow
def test_markup_in_a_summary_is_escaped_and_a_link_can_only_be_the_case_s_log(tmp_path, finished):
    _, run_dir = finished
    d = copied_run(run_dir, tmp_path / "r")
    _edited_summary(d, lambda s: s["campaign"].update(name="<script>alert(1)</script>"))
    r = dockctl("report", d, "-o", tmp_path / "r.html")
    assert r.returncode == 0, r.stderr
    page = (tmp_path / "r.html").read_text()
    assert "<script" not in page and "&lt;script&gt;alert(1)&lt;/script&gt;" in page
    assert "javascript:" not in page
    for field, value, problem in (
        (
            "campaign",
            {"case_count": "<script>alert(1)</script>"},
            "campaign.case_count: Input should be a valid integer",
        ),
        (
            "failed_cases",
            {"log": "javascript:alert(1)"},
            "failed_cases.0: log 'javascript:alert(1)' is not the case's log "
            "(logs/c0000_x-0.3.mcap)",
        ),
        (
            "failed_cases",
            {"log": "/etc/passwd"},
            "failed_cases.0: log '/etc/passwd' is not the case's log (logs/c0000_x-0.3.mcap)",
        ),
    ):
        d = copied_run(run_dir, tmp_path / f"r{len(problem)}")
        _edited_summary(
            d, lambda s, f=field, v=value: (s[f] if f == "campaign" else s[f][0]).update(v)
        )
        r = dockctl("report", d, "-o", tmp_path / "x.html")
        assert (r.returncode, r.stderr) == (
            2,
            f"{d / 'summary.json'}: not a dockctl summary ({problem})\n",
        )
        assert not (tmp_path / "x.html").exists()


@pytest.mark.slow
def test_a_forged_table_row_with_a_link_is_refused_and_its_cases_run_again(tmp_path, finished):
    f, run_dir = finished
    d = copied_run(run_dir, tmp_path / "r")
    edited_table(d, 0, log="javascript:alert(1)")
    r = dockctl("report", d, "-o", tmp_path / "x.html")
    assert (r.returncode, r.stderr) == (
        2,
        f"{d / 'cases.parquet'}: not a dockctl cases table (a log is not its case's own "
        "(logs/ID.mcap))\n",
    )
    assert not (tmp_path / "x.html").exists()
    (d / "summary.json").unlink()
    r = dockctl("run", f, "-o", d, "--resume", "--logs", "all", "-j", "1")
    assert r.returncode == 0, r.stderr
    assert (
        f"{d / 'cases.parquet'}: skipped, a log is not its case's own (logs/ID.mcap)"
    ) in r.stderr
    assert "javascript:" not in (d / "report.html").read_text()
    assert cases(d) == cases(run_dir)


# --- item 9: journal rows, summaries and state files that are not what dockctl wrote ----------


@pytest.mark.parametrize(
    "edit, problem",
    [
        ({"time_to_dock_s": float("nan")}, "time_to_dock_s is not a finite number"),
        ({"tau_u.peak_command": float("inf")}, "tau_u.peak_command is not a finite number"),
        # issue 45, item 16: a number no mission can give (the others: the test below)
        ({"attempts": 10**15}, "attempts holds a number dockctl does not write (0 to 10)"),
        ({"log": "/tmp/elsewhere.mcap"}, "a log is not its case's own (logs/ID.mcap)"),
        ({"success": True}, "a success does not match its outcome"),
        ({"outcome": "landed"}, "an outcome is not one of dockctl's"),
        ({"id": "c0001_x-0.3"}, "an id is not its index's case"),
        ({"id": "<b>c0</b>"}, "an id is not a case id (cNNNN and its swept values)"),
        ({"index": 1}, "a case appears twice"),
        ({"index": 60, "id": "c0060", "log": None}, "an index is not a case of this run"),
    ],
)
@pytest.mark.slow
def test_table_rows_that_are_not_what_dockctl_wrote_are_skipped(tmp_path, finished, edit, problem):
    f, run_dir = finished
    d = copied_run(run_dir, tmp_path / "r")
    edited_table(d, 0, **edit)
    r = dockctl("run", f, "-o", d, "--resume", "--logs", "all", "-j", "1", "--no-report")
    assert r.returncode == 0, r.stderr
    notices = r.stderr.splitlines()
    assert notices[:2] == [
        f"{d / 'cases.parquet'}: skipped, {problem}",
        "the cases of skipped parts run again",
    ]
    assert notices[-1].startswith("[6/6] ") and "[0/6]" not in r.stderr  # every case again
    assert cases(d) == cases(run_dir)


@pytest.mark.parametrize(
    "edit, problem",
    [
        (
            {"time_to_dock_s": 1e300},
            "time_to_dock_s holds a number dockctl does not write (0 to 36000)",
        ),
        ({"margin": 7.0}, "margin holds a number dockctl does not write (-inf to 1)"),
        ({"tau_u.fraction": -0.5}, "tau_u.fraction holds a number dockctl does not write (0 to 1)"),
        ({"energy_j": -1.0}, "energy_j holds a number dockctl does not write (0 to 1e+12)"),
    ],
)
def test_a_table_number_outside_what_dockctl_writes_is_its_problem(
    tmp_path, finished, edit, problem
):
    """Issue 45, item 16: every path that reads a table asks Table.problem (the resume above)."""
    d = copied_run(finished[1], tmp_path / "r")
    assert Table(d / TABLE).problem() is None
    edited_table(d, 0, **edit)
    assert Table(d / TABLE).problem() == problem


# --- issue 45, item 14: decompression bombs ----------------------------------------------------


def test_a_part_that_inflates_to_far_more_than_its_rows_is_skipped_unread(tmp_path, finished):
    """One row whose error text is 200 MB of one letter: 9 KB of zstd. Its size is read from
    the metadata, and nothing of it is decompressed (the allocator stays below a megabyte)."""
    f, run_dir = finished
    d = copied_run(run_dir, tmp_path / "r")
    t = pq.read_table(d / TABLE).slice(0, 1)
    j = t.schema.get_field_index("error")
    bomb = t.set_column(j, t.schema.field(j), pa.array(["x" * 200_000_000], pa.string()))
    (d / "journal").mkdir()
    part = d / "journal" / "00000000.parquet"
    pq.write_table(bomb, part, compression="zstd")
    del bomb, t
    assert part.stat().st_size < 100_000
    before = pa.total_allocated_bytes()
    problem = Table(part).problem()
    size, _, why = problem.partition(" bytes uncompressed, ")
    assert int(size.replace(",", "")) > 200_000_000 and why == "more than dockctl writes in 1 rows"
    assert pa.total_allocated_bytes() - before < 1_000_000
    r = dockctl("run", f, "-o", d, "--resume", "--logs", "all", "-j", "1", "--no-report")
    assert r.returncode == 0, r.stderr
    assert r.stderr.splitlines()[0] == f"{part}: skipped, {problem}"
    assert cases(d) == cases(run_dir) and not (d / "journal").exists()


def test_a_table_of_more_rows_than_its_campaign_has_cases_is_refused(tmp_path, finished):
    """Rows repeated to 3000 (a few kilobytes compressed): more than the 6 cases of the run
    a resume reads it for, and the row count is all that is read."""
    f, run_dir = finished
    d = copied_run(run_dir, tmp_path / "r")
    t = pq.read_table(d / TABLE)
    pq.write_table(pa.concat_tables([t] * 500), d / TABLE, compression="zstd")
    assert Table(d / TABLE).problem(6) == "3,000 rows, more than a campaign of 6 cases has"
    r = dockctl("run", f, "-o", d, "--resume", "--logs", "all", "-j", "1", "--no-report")
    assert r.returncode == 0, r.stderr
    assert r.stderr.splitlines()[0] == (
        f"{d / TABLE}: skipped, 3,000 rows, more than a campaign of 6 cases has"
    )
    assert cases(d) == cases(run_dir)


def test_a_part_of_another_run_is_skipped_and_a_part_cut_short_is_no_table(tmp_path, finished):
    f, run_dir = finished
    d = copied_run(run_dir, tmp_path / "r")
    (d / "journal").mkdir()
    (tmp_path / "other").mkdir()
    other = finished_run(tmp_path / "other", QUICK.replace("seed: 3", "seed: 4"), "--no-report")[1]
    shutil.copy(other / "cases.parquet", d / "journal" / "00000000.parquet")
    (d / "journal" / "00000001.parquet").write_bytes((d / "cases.parquet").read_bytes()[:300])
    r = dockctl("run", f, "-o", d, "--resume", "-j", "1", "--no-report")
    assert r.returncode == 0, r.stderr
    lines = r.stderr.splitlines()
    assert lines[0] == (
        f"{d / 'journal' / '00000000.parquet'}: skipped, written by another run (its "
        "campaign, --seed or --set differ)"
    )
    assert lines[1].startswith(f"{d / 'journal' / '00000001.parquet'}: skipped, not readable")
    assert lines[2] == "the cases of skipped parts run again" and "[6/6]" not in r.stderr
    assert cases(d) == cases(run_dir) and not (d / "journal").exists()


@pytest.mark.parametrize(
    "edit, problem",
    [
        (
            lambda s: s["failed_cases"][0].update(saturation=[]),
            "failed_cases.0.saturation: Input should be an object",
        ),
        (
            lambda s: s["aggregate"].update(by_axis=[]),
            "aggregate.by_axis: Input should be an object",
        ),
        (
            lambda s: s["aggregate"]["saturation"].pop("tau_w"),
            "aggregate: saturation is not by actuator (tau_u, tau_w, tau_p, tau_r, then thruster_N)",
        ),
        (
            lambda s: s["failed_cases"][0].update(id="c" + "9" * 5000),
            "failed_cases.0: id 'c" + "9" * 39 + "...' is not a case id (cNNNN and its swept "
            "values)",
        ),
        (
            lambda s: s["failed_cases"][0].update(success=True),
            "failed_cases.0: success true with outcome timeout",
        ),
    ],
)
def test_a_summary_edited_out_of_shape_is_a_located_exit_2(tmp_path, finished, edit, problem):
    f, run_dir = finished
    d = copied_run(run_dir, tmp_path / "r")
    _edited_summary(d, edit)
    for args in (("report", d), ("run", f, "-o", tmp_path / "rerun", "--failed-from", d)):
        r = dockctl(*args)
        prefix = "--failed-from: " if args[0] == "run" else ""
        assert (r.returncode, r.stderr) == (
            2,
            f"{prefix}{d / 'summary.json'}: not a dockctl summary ({problem})\n",
        )
    assert not (tmp_path / "rerun").exists()


@pytest.mark.slow
@pytest.mark.parametrize("name", ["run.json", "summary.json", "tracks.jsonl"])
def test_json_nested_too_deep_is_refused_not_a_crash(tmp_path, finished, name):
    f, run_dir = finished
    d = copied_run(run_dir, tmp_path / "r")
    (d / name).write_text("[" * 100_000 + "\n")
    if name.endswith(".jsonl"):
        r = dockctl("run", f, "-o", d, "--resume", "--logs", "all", "-j", "1")
        assert r.returncode == 0, r.stderr
        assert f"{d / name}:1: skipped, " in r.stderr
        return
    r = dockctl("report", d) if name == "summary.json" else dockctl("run", f, "-o", d, "--resume")
    assert r.returncode == 2
    assert r.stderr.startswith(f"{d / name}: not valid JSON (")
    assert "\n" not in r.stderr.rstrip("\n")


def test_a_case_id_of_5000_digits_is_no_case(tmp_path):
    r = dockctl("run", "scenarios/smoke.yaml", "-o", tmp_path / "r", "--only", "c" + "1" * 5000)
    assert (r.returncode, r.stderr) == (
        2,
        "--only c" + "1" * 39 + "...: no such case in smoke "
        "(ids c0000 to c0003, see dockctl cases)\n",
    )


# --- items 8 and 9: logs ----------------------------------------------------------------------


def _rewritten(log, to, metadata=None, attachment=None, message=None):
    """A copy of log written by mcap's own writer, with metadata records, the attachment's
    data or each message's data replaced (metadata: {name: {key: value}} merged in)."""
    with open(log, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        records = list(reader.iter_messages())
        meta = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
        atts = [(a.name, a.media_type, a.data) for a in reader.iter_attachments()]
    for name, values in (metadata or {}).items():  # a value None drops its key
        merged = {**meta.get(name, {}), **values}
        meta[name] = {k: v for k, v in merged.items() if v is not None}
    with open(to, "wb") as out:
        w = Writer(out, compression=CompressionType.ZSTD)
        w.start()
        ids = {}
        for sid, s in summary.schemas.items():
            ids[sid] = w.register_schema(s.name, s.encoding, s.data)
        chans = {
            cid: w.register_channel(c.topic, c.message_encoding, ids.get(c.schema_id, 0))
            for cid, c in summary.channels.items()
        }
        for _, channel, m in records:
            data = message(channel.topic, m.data) if message else m.data
            w.add_message(chans[channel.id], m.log_time, data, m.publish_time)
        for name, values in meta.items():
            w.add_metadata(name, values)
        for name, media, data in atts:
            w.add_attachment(0, 0, name, media, attachment if attachment is not None else data)
        w.finish()
    return to


@pytest.fixture(scope="module")
def log(finished):
    return sorted((finished[1] / "logs").iterdir())[0]


@pytest.mark.parametrize(
    "outcome, problem",
    [
        ({"outcome": "{not json"}, "its outcome metadata is not JSON values"),
        (
            {"time_to_dock_s": '"twelve"'},
            "its outcome metadata is not a case's outcome "
            "(time_to_dock_s: Input should be a valid number)",
        ),
        (
            {"outcome": '"docked"', "success": "false"},
            "its outcome metadata is not a case's outcome (success false with outcome docked)",
        ),
    ],
)
def test_a_log_whose_outcome_metadata_is_not_an_outcome_is_a_located_exit_2(
    tmp_path, log, outcome, problem
):
    bad = _rewritten(log, tmp_path / "bad.mcap", metadata={"outcome": outcome})
    for args in (("inspect", bad), ("inspect", bad, "--json")):
        r = dockctl(*args)
        assert (r.returncode, r.stdout, r.stderr) == (2, "", f"{bad}: {problem}\n")


def test_a_log_missing_an_outcome_key_is_a_located_exit_2(tmp_path, log):
    bad = _rewritten(log, tmp_path / "bad.mcap", metadata={"outcome": {"outcome": None}})
    r = dockctl("inspect", bad)
    assert (r.returncode, r.stderr) == (
        2,
        f"{bad}: its outcome metadata is not a case's outcome (outcome: Field required)\n",
    )


def test_an_attachment_that_is_not_text_is_not_extracted(tmp_path, log):
    bad = _rewritten(log, tmp_path / "bad.mcap", attachment=b"\xff\xfe not utf-8")
    r = dockctl("inspect", bad, "--extract-scenario", tmp_path / "s.yaml")
    assert r.returncode == 2
    assert r.stderr == f"{bad}: its scenario.yaml attachment is not UTF-8 text\n"
    assert not (tmp_path / "s.yaml").exists()


def test_cdr_messages_of_the_wrong_size_are_a_located_exit_2(tmp_path, log):
    bad = _rewritten(
        log,
        tmp_path / "bad.mcap",
        message=lambda topic, data: data + b"\0" if topic == "/docking" else data,
    )
    r = dockctl("plot", bad, "-o", tmp_path / "figs")
    assert (r.returncode, r.stderr) == (
        2,
        f"{bad}: /docking holds messages that are not its schema's size\n",
    )


def test_an_lz4_chunk_that_inflates_past_its_declared_size_is_refused(tmp_path):
    import resource

    packed = lz4.frame.compress(bytes(200 << 20), store_size=False)
    assert len(packed) < 2_000_000  # a 200 MB chunk in under 2 MB
    bomb = one_chunk_log(tmp_path / "bomb.mcap", "lz4", packed, declared=1000)
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    for args in (("inspect", bomb), ("plot", bomb, "-o", tmp_path / "figs")):
        r = dockctl(*args)
        assert (r.returncode, r.stderr) == (
            2,
            f"{bomb}: damaged MCAP file (a chunk's lz4 frame holds more than 1,000 bytes)\n",
        )
    grown_kib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - before
    assert grown_kib < 50_000  # never the 200 MB it would inflate to


def test_an_lz4_chunk_that_keeps_its_word_is_read(tmp_path, log):
    good = tmp_path / "lz4.mcap"
    with open(log, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        records = list(reader.iter_messages())
        meta = [(m.name, dict(m.metadata)) for m in reader.iter_metadata()]
    with open(good, "wb") as out:
        w = Writer(out, compression=CompressionType.LZ4)
        w.start()
        ids = {s: w.register_schema(v.name, v.encoding, v.data) for s, v in summary.schemas.items()}
        ch = {
            c: w.register_channel(v.topic, v.message_encoding, ids[v.schema_id])
            for c, v in summary.channels.items()
        }
        for _, channel, m in records:
            w.add_message(ch[channel.id], m.log_time, m.data, m.publish_time)
        for name, values in meta:
            w.add_metadata(name, values)
        w.finish()
    r = dockctl("inspect", good)
    assert r.returncode == 0, r.stderr
    assert r.stdout == dockctl("inspect", log).stdout.replace(str(log), str(good))


def test_a_run_of_an_earlier_dockctl_says_so(tmp_path, finished):
    """A summary that kept every row in it (a list of cases, no table) is an earlier dockctl's."""
    _, run_dir = finished
    d = copied_run(run_dir, tmp_path / "r")
    _edited_summary(d, lambda s: (s.pop("table"), s.update(cases=s.pop("failed_cases"))))
    r = dockctl("report", d)
    assert (r.returncode, r.stderr) == (
        2,
        f"{d / 'summary.json'}: not a dockctl summary (written by an earlier dockctl, before "
        "the cases table: run it again)\n",
    )


def test_a_run_of_a_dockctl_before_the_margins_says_so(tmp_path, finished):
    _, run_dir = finished
    d = copied_run(run_dir, tmp_path / "r")
    _edited_summary(d, lambda s: s["aggregate"].pop("margin"))
    r = dockctl("report", d)
    assert (r.returncode, r.stderr) == (
        2,
        f"{d / 'summary.json'}: not a dockctl summary (written by an earlier dockctl, before "
        "the margins: run it again)\n",
    )
