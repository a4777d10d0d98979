#!/usr/bin/env python3
"""Two or more builds of mudline side by side on one scene, in interleaved rounds.

    python3 scripts/bench_builds.py [--rounds 8] [--scene examples/scenes/spudcan_clay.toml]
        [--spacing 0.5] [--threads 1,2] [--steps 1000] BIN_A BIN_B [BIN ...]

Each round runs `BIN bench SCENE --threads T` once per build and thread count,
in the same order, so a slow stretch of a shared machine falls on every build
alike. Prints, per build and thread count, the median, best and worst
particle-steps/s over the rounds and the median's ratio to the first build's.
On this project's 2-core machine one run of the same build varies by up to 2x
from minute to minute; compare medians over at least 8 rounds, and instruction
counts (`valgrind --tool=cachegrind`) for changes of a few per cent.
"""

import argparse
import statistics
import subprocess
import sys


def one_run(binary, args, threads):
    cmd = [binary, "bench", args.scene, "--threads", str(threads), "--steps", str(args.steps), "--warmup", "100"]
    if args.spacing is not None:
        cmd += ["--spacing", str(args.spacing)]
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        sys.exit(f"{binary}: bench failed:\n{p.stderr}")
    # the table's row: variant (two words), particles, steps, wall, particle-steps/s, ...
    rows = [line.split() for line in p.stdout.splitlines() if line.split()[1:2] in (["thread"], ["threads"])]
    if not rows:
        sys.exit(f"{binary}: no result row in\n{p.stdout}")
    return float(rows[-1][5]), rows[-1][2]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("builds", nargs="+", metavar="BIN")
    ap.add_argument("--rounds", type=int, default=8)
    ap.add_argument("--scene", default="examples/scenes/spudcan_clay.toml")
    ap.add_argument("--spacing", type=float)
    ap.add_argument("--threads", default="1,2")
    ap.add_argument("--steps", type=int, default=1000)
    args = ap.parse_args()
    if len(args.builds) < 2:
        sys.exit("give at least two builds to compare")
    threads = [int(t) for t in args.threads.split(",")]
    speed = {(b, t): [] for b in args.builds for t in threads}
    particles = "?"
    for r in range(args.rounds):
        for t in threads:
            for b in args.builds:
                s, particles = one_run(b, args, t)
                speed[(b, t)].append(s)
        print(f"round {r + 1}/{args.rounds} done", file=sys.stderr, flush=True)
    print(f"{args.scene}, {particles} particles, {args.steps} steps per run, {args.rounds} rounds")
    print(f"{'build':40s} {'threads':>7s} {'median':>10s} {'best':>10s} {'worst':>10s} {'median / first':>15s}")
    for t in threads:
        first = statistics.median(speed[(args.builds[0], t)])
        for b in args.builds:
            v = speed[(b, t)]
            med = statistics.median(v)
            print(f"{b:40s} {t:7d} {med:10.3e} {max(v):10.3e} {min(v):10.3e} {med / first:15.3f}")


if __name__ == "__main__":
    main()
