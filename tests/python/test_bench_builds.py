"""scripts/bench_builds.py: the interleaved comparison of builds reads `mudline bench`'s table."""

import pathlib
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[2]


def test_two_builds_side_by_side_on_the_clay_scene(mudline):
    binary = mudline
    out = subprocess.run(
        [sys.executable, str(ROOT / "scripts" / "bench_builds.py"), "--rounds", "2", "--threads", "1,2",
         "--steps", "20", "--spacing", "1.0", binary, binary],
        capture_output=True, text=True, check=True, cwd=ROOT,
    ).stdout
    # the clay at Δd 1 m: 15 × 25 particles
    assert "375 particles, 20 steps per run, 2 rounds" in out
    rows = [line.split() for line in out.splitlines() if line.startswith(binary)]
    assert [r[1] for r in rows] == ["1", "1", "2", "2"]
    for r in rows:
        median, best, worst = float(r[2]), float(r[3]), float(r[4])
        assert 0 < worst <= median <= best
    # each thread count's first row is the reference of the ratio column
    assert float(rows[0][5]) == 1.0 and float(rows[2][5]) == 1.0
