"""A campaign at scale, and one mission from the shell.

- N cases (default 1,000,000) of monte_carlo.yaml's draws with a 0.2 s mission (20 steps) and
  no logs at -j 2: wall time, dockctl's own process's peak resident memory and CPU (user +
  system, its workers not counted) per case, the run directory's bytes per case; the report
  of that run drawn again (`dockctl report DIR -o FILE`), its wall time and peak memory; the
  same campaign on a Dask LocalCluster of 2 workers (--dask); a resume of the run interrupted
  at about half way (SIGINT), whose table must be the same bytes (--resume-check);
- the 1000-case monte_carlo.yaml at -j 1 and -j 2: the speed-up, and its case-steps per
  second at -j 2 against twice the core's single-core figure on its first 100 cases (as
  bench_core measures it: the core alone, in this process);
- one mission (paper_docking.yaml: its log and its report) from the shell, best of three.

Each figure is a real `dockctl` process. The last line printed is a JSON object.

    python bench/bench_scale.py [--cases N] [--dask] [--resume-check]
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import yaml

ROOT = Path(__file__).resolve().parent.parent
MC = ROOT / "scenarios" / "monte_carlo.yaml"
ONE = ROOT / "scenarios" / "paper_docking.yaml"
TICK = os.sysconf("SC_CLK_TCK")


class Watched:
    """A dockctl process with its own peak resident memory sampled (VmHWM) and its own CPU
    read when it has exited but before it is reaped (its workers are its children: not
    counted)."""

    def __init__(self, args: list[str], stop_at: float | None = None):
        self.t0 = time.perf_counter()
        cmd = [sys.executable, "-m", "dockctl", *args]
        self.err = tempfile.TemporaryFile()  # noqa: SIM115 - closed in wait; not a pipe: the
        # process is waited for before its output is read
        self.proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=self.err)
        self.peak_kib = 0
        self.stop_at = stop_at
        self.exited = threading.Event()
        self.sampler = threading.Thread(target=self._sample, daemon=True)
        self.sampler.start()

    def _sample(self) -> None:
        sent = False
        while not self.exited.is_set():  # never poll(): that would reap it before wait reads
            try:
                status = Path(f"/proc/{self.proc.pid}/status").read_text()
                hwm = next(x for x in status.splitlines() if x.startswith("VmHWM"))
                self.peak_kib = max(self.peak_kib, int(hwm.split()[1]))
            except (OSError, StopIteration):
                pass
            if self.stop_at and not sent and time.perf_counter() - self.t0 > self.stop_at:
                self.proc.send_signal(signal.SIGINT)
                sent = True
            time.sleep(0.02)

    def wait(self) -> dict:
        os.waitid(os.P_PID, self.proc.pid, os.WEXITED | os.WNOWAIT)  # exited, not reaped
        fields = Path(f"/proc/{self.proc.pid}/stat").read_text().rsplit(")", 1)[1].split()
        cpu = (int(fields[11]) + int(fields[12])) / TICK  # utime + stime of itself alone
        self.exited.set()
        self.sampler.join()
        self.proc.wait()
        wall = time.perf_counter() - self.t0
        self.err.seek(0)
        stderr = self.err.read().decode()[-2000:]
        self.err.close()
        return {
            "code": self.proc.returncode,
            "wall_s": wall,
            "cpu_s": cpu,
            "peak_mib": self.peak_kib / 1024,
            "stderr": stderr,
        }


def _du(path: Path) -> int:
    return sum(p.stat().st_size for p in path.rglob("*") if p.is_file())


def _scale_campaign(tmp: Path, n: int) -> Path:
    doc = yaml.safe_load(MC.read_text())
    doc["name"] = f"scale_{n}"
    doc["base"]["time_limit_s"] = 0.2
    doc["monte_carlo"]["cases"] = n
    path = tmp / "scale.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


def scale(tmp: Path, n: int, dask: bool, resume_check: bool) -> dict:
    f = _scale_campaign(tmp, n)
    base = ["run", str(f), "--logs", "none", "-q", "-j", "2"]
    r = Watched([*base, "-o", str(tmp / "scale")])
    got = r.wait()
    if got["code"] not in (0, 1):
        raise SystemExit(f"dockctl run exited {got['code']}: {got['stderr']}")
    out = {
        "cases": n,
        "wall_s": round(got["wall_s"], 1),
        "peak_mib": round(got["peak_mib"], 1),
        "driver_cpu_us_per_case": round(1e6 * got["cpu_s"] / n, 1),
        "bytes_per_case": round(_du(tmp / "scale") / n, 1),
    }
    rep = Watched(["report", str(tmp / "scale"), "-o", str(tmp / "report.html")]).wait()
    out["report_wall_s"] = round(rep["wall_s"], 2)
    out["report_peak_mib"] = round(rep["peak_mib"], 1)
    if dask:
        d = Watched([*base, "-o", str(tmp / "dask"), "--executor", "dask"]).wait()
        out["dask_wall_s"] = round(d["wall_s"], 1)
        out["dask_vs_local"] = round(d["wall_s"] / got["wall_s"] - 1, 3)
    if resume_check:
        cut = Watched([*base, "-o", str(tmp / "cut")], stop_at=0.5 * got["wall_s"]).wait()
        finished = len(pq.read_table(tmp / "cut" / "cases.parquet", columns=["index"]))
        again = Watched([*base, "-o", str(tmp / "cut"), "--resume"]).wait()
        same = (tmp / "cut" / "cases.parquet").read_bytes() == (
            tmp / "scale" / "cases.parquet"
        ).read_bytes()
        out["resume"] = {
            "interrupted_exit": cut["code"],
            "finished_before": finished,
            "resume_wall_s": round(again["wall_s"], 1),
            "resume_peak_mib": round(again["peak_mib"], 1),
            "same_table_bytes": same,
        }
    return out


def _case_steps(run_dir: Path) -> int:
    dt = yaml.safe_load((run_dir / "campaign.yaml").read_text())["base"]["dt"]
    end = pq.read_table(run_dir / "cases.parquet", columns=["end_time_s"]).column(0).to_numpy()
    return int(np.round(end / dt).sum())


def core_rate(n: int) -> float:
    """Case-steps per second of the core alone on one core, on monte_carlo.yaml's first n
    cases (packed before the clock starts; the core loaded)."""
    from dockctl.campaign import Cases, load
    from dockctl.sim.mission import simulate_case, warm
    from dockctl.sim.pack import pack

    cases = Cases(load(MC).campaign)
    specs = [cases[i] for i in range(n)]
    consts = pack([cases.scenario(c) for c in specs])
    warm()
    t0 = time.perf_counter()
    results = [simulate_case(k, c.seed) for k, c in zip(consts, specs, strict=True)]
    wall = time.perf_counter() - t0
    steps = sum(round(r.end_time_s / float(k["dt"])) for r, k in zip(results, consts, strict=True))
    return steps / wall


def parallel(tmp: Path) -> dict:
    """monte_carlo.yaml at -j 1 and -j 2 (best of two each, alternately)."""
    walls = {1: float("inf"), 2: float("inf")}
    for _ in range(2):
        for j in (1, 2):
            args = ["run", str(MC), "-o", str(tmp / f"mc{j}"), "--force", "--logs", "none"]
            r = Watched([*args, "-q", "--no-report", "-j", str(j)]).wait()
            walls[j] = min(walls[j], r["wall_s"])
    steps = _case_steps(tmp / "mc2")
    per_core = core_rate(100)
    return {
        "mc_wall_s_j1": round(walls[1], 2),
        "mc_wall_s_j2": round(walls[2], 2),
        "mc_speedup_j2": round(walls[1] / walls[2], 3),
        "mc_case_steps_per_s_j2": round(steps / walls[2]),
        "core_case_steps_per_s_1core": round(per_core),
        "mc_j2_vs_twice_core": round(steps / walls[2] / (2 * per_core), 3),
    }


def one_mission(tmp: Path) -> dict:
    """paper_docking.yaml (one case, its log and report), best of three, from the shell."""
    best = float("inf")
    for k in range(3):
        r = Watched(["run", str(ONE), "-o", str(tmp / f"one{k}"), "-q"]).wait()
        best = min(best, r["wall_s"])
    return {"one_mission_wall_s": round(best, 2)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", type=int, default=1_000_000)
    ap.add_argument("--dask", action="store_true", help="the same campaign on a LocalCluster")
    ap.add_argument("--resume-check", action="store_true", help="interrupt, resume, compare")
    ap.add_argument("--only", choices=("scale", "parallel", "one"), default=None)
    a = ap.parse_args()
    figures: dict = {}
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        if a.only in (None, "one"):
            figures |= one_mission(tmp)
        if a.only in (None, "parallel"):
            figures |= parallel(tmp)
        if a.only in (None, "scale"):
            figures["scale"] = scale(tmp, a.cases, a.dask, a.resume_check)
    for k, v in figures.items():
        print(f"{k}: {v}")
    print(json.dumps(figures))


if __name__ == "__main__":
    main()
