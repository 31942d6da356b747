"""The digests of whole run directories, for a refactoring that must keep every byte.

    .venv/bin/python tests/golden/digests.py           # compare with digests.json
    .venv/bin/python tests/golden/digests.py --write   # record them (say why in the commit)

Runs every shipped scenario (the large campaigns on their first cases, two of them with all
their rows) through the command line and hashes each file of its run directory: rows,
summaries, report, logs. The goldens of tests/test_golden.py hold the core's numbers; these
hold everything a user reads. About a minute on two cores.
"""

from __future__ import annotations

import hashlib
import json
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent.parent
DIGESTS = HERE / "digests.json"
FIRST = ",".join(f"c{i:04d}" for i in range(12))
# (name, scenario, extra options)
RUNS = (
    ("smoke", "smoke", ()),
    ("current_sweep", "current_sweep", ()),
    ("paper_predock", "paper_predock", ()),
    ("paper_docking", "paper_docking", ()),
    ("monte_carlo", "monte_carlo", ("--only", FIRST)),
    ("at_sea", "at_sea", ("--only", FIRST)),
    ("moving_sea", "moving_sea", ("--only", FIRST)),
    ("rough_sea", "rough_sea", ("--only", FIRST)),
    ("harsh_sea", "harsh_sea", ("--only", FIRST)),
    ("current_limit", "current_limit", ("--only", FIRST)),
    ("paper_vs_robust", "paper_vs_robust", ("--only", FIRST)),
    ("controllers", "controllers", ("--only", FIRST)),
    ("rough_sea_rows", "rough_sea", ("--set", "monte_carlo.cases=300", "--logs", "none")),
)


def _digests(run: Path) -> dict[str, str]:
    return {
        str(p.relative_to(run)): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(run.rglob("*"))
        if p.is_file()
    }


def measure() -> dict[str, dict[str, str]]:
    out = {}
    dockctl = Path(sys.executable).parent / "dockctl"
    with tempfile.TemporaryDirectory() as tmp:
        for name, scenario, extra in RUNS:
            # relative to the run's folder: the summaries name the run directory as given
            cmd = [str(dockctl), "run", str(ROOT / "scenarios" / f"{scenario}.yaml")]
            subprocess.run([*cmd, "-o", name, "-q", *extra], cwd=tmp, check=False)
            out[name] = _digests(Path(tmp) / name)
    return out


def main() -> int:
    got = measure()
    if "--write" in sys.argv:
        DIGESTS.write_text(json.dumps(got, indent=1, sort_keys=True) + "\n")
        return 0
    want = json.loads(DIGESTS.read_text())
    moved = [
        f"{name}/{f}"
        for name in sorted(set(want) | set(got))
        for f in sorted(set(want.get(name, {})) | set(got.get(name, {})))
        if want.get(name, {}).get(f) != got.get(name, {}).get(f)
    ]
    print("\n".join(f"changed: {m}" for m in moved) or "every byte as recorded")
    return 1 if moved else 0


if __name__ == "__main__":
    sys.exit(main())
