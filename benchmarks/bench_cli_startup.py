"""The command line's fixed cost: wall time of `coham --version`, `coham --help`, a command's
`--help`, and `coham cue` / `coham summary` on a 2-sample-second log (where the work itself is
nothing, so what is measured is the start: the interpreter, the imports, the parsing). Median of
``--repeat`` runs each, after one warm-up run (the file cache warm, as a user's second call).

    .venv/bin/python benchmarks/bench_cli_startup.py [--repeat 7]

Also prints what `import coham.cli` imports of the heavy libraries (none, by design: each
command imports what it needs when it runs) and the largest imports of `coham cue`'s path
(`python -X importtime`).
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd

BIN = Path(sys.executable).parent / "coham"
FLOOR_S = {"--version": 0.3, "--help": 0.3}
FIXED_FLOOR_S = 0.5


def wall(cmd: list[str], repeat: int) -> float:
    subprocess.run(cmd, capture_output=True, check=True)
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        subprocess.run(cmd, capture_output=True, check=True)
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=7)
    args = ap.parse_args()
    tmp = Path(tempfile.mkdtemp())
    t = np.arange(0, 2, 0.01)
    pd.DataFrame({"t_s": t, "nz_g": np.ones_like(t), "stick_pitch_lbf": np.zeros_like(t)}).to_csv(
        tmp / "log.csv", index=False
    )
    subprocess.run(
        [str(BIN), "cue", str(tmp / "log.csv"), "-o", str(tmp / "run.csv")], check=True, capture_output=True
    )
    cases = [
        ("coham --version", [str(BIN), "--version"], FLOOR_S["--version"]),
        ("coham --help", [str(BIN), "--help"], FLOOR_S["--help"]),
        ("coham cue --help", [str(BIN), "cue", "--help"], FIXED_FLOOR_S),
        ("coham cue (2 s log)", [str(BIN), "cue", str(tmp / "log.csv"), "-o", str(tmp / "o.csv")], None),
        ("coham summary (2 s run)", [str(BIN), "summary", str(tmp / "run.csv")], None),
        ("python -c pass", [sys.executable, "-c", "pass"], None),
        ("python -c 'import pandas'", [sys.executable, "-c", "import pandas"], None),
    ]
    print(f"{'command':32s} {'median [s]':>10s}  floor")
    for name, cmd, floor in cases:
        s = wall(cmd, args.repeat)
        verdict = "" if floor is None else f"< {floor:g} s: {'met' if s < floor else 'NOT MET'}"
        print(f"{name:32s} {s:10.3f}  {verdict}")
    heavy = subprocess.run(
        [
            sys.executable,
            "-c",
            "import sys, coham.cli; print(sorted({m.split('.')[0] for m in sys.modules} & "
            "{'numpy', 'pandas', 'scipy', 'pyarrow', 'matplotlib', 'plotly', 'jsbsim', 'dask'}))",
        ],
        capture_output=True,
        text=True,
        check=True,
    ).stdout.strip()
    print(f"heavy libraries `import coham.cli` loads: {heavy}")
    prof = subprocess.run(
        [
            sys.executable,
            "-X",
            "importtime",
            "-c",
            "from coham.cueing import cue; from coham.metrics import summarize",
        ],
        capture_output=True,
        text=True,
        check=True,
    ).stderr
    rows = []
    for line in prof.splitlines():
        parts = line.split("|")
        if len(parts) == 3 and parts[1].strip().isdigit() and not parts[2].startswith("   "):
            rows.append((int(parts[1]), parts[2].strip()))
    print(
        "top-level imports of cue + summarize [ms]: "
        + ", ".join(f"{n} {us / 1e3:.0f}" for us, n in sorted(rows)[-5:])
    )


if __name__ == "__main__":
    main()
