#!/usr/bin/env python3
"""Probabilistic spudcan penetration: a parameter sweep of the spudcan FMU on Dask.

N FMU instances run with soil parameters drawn from the distributions of a
sweep file (TOML, e.g. examples/sweeps/sand.toml), each as one Dask task on a
`distributed` cluster (a LocalCluster with one single-threaded worker process
per core, or `--scheduler ADDRESS` for a running one). Each run is the main
job's velocity control (FMPy's `simulate_fmu`, a constant downward `velocity`
input) from the scene's start to the target d/D. Each curve is interpolated
onto a common d/D grid and the P10 / P50 / P90 of resistance and excess pore
pressure below the base are taken per grid point:

    OUT/quantiles.csv   penetration_over_diameter [-], runs, resistance_p10_pa, resistance_p50_pa,
                        resistance_p90_pa, excess_pore_pressure_p10_pa, ..._p50_pa, ..._p90_pa
    OUT/curves.csv      every finished run on the grid: sample, penetration_over_diameter,
                        resistance_pa, excess_pore_pressure_pa
    OUT/samples.csv     every sample: its parameters, status (ok / failed), wall_s, cpu_s (its
                        process's CPU time), final d/D, solver threads, the FMU's message if it failed
    OUT/quantiles.png   the P10-P90 bands and P50 of both against d/D, over the runs

A run that fails (the FMU returns an error) is printed with its sample number,
parameters and the FMU's message, marked failed in samples.csv and left out of
the quantiles.

The sweep file (top-level keys; `parameters` is required, the rest default):

    fmu = "sand"          sand (target/fmu/Spudcan.fmu), clay (SpudcanClay.fmu) or a path to an .fmu
    spacing_m = 0.5       particle spacing [m] (default: the FMU's scene's)
    velocity_m_s = 0.2    downward speed [m/s] (default: the FMU's `velocity` start value)
    to = 0.3              target d/D
    samples = 8           number of runs
    seed = 1              numpy default_rng seed
    grid_step = 0.01      d/D spacing of the quantile grid
    step_s = 0.1          communication step [s]
    [fixed]               start values shared by every run, e.g. drainage = "coupled"
    [parameters.NAME]     one of the FMU's Real parameters, with `distribution` =
        "normal"          mean, sd; optional min / max truncate (redrawn until inside)
        "lognormal"       mean, sd of the value itself (not of its log); optional min / max
        "uniform"         min, max

Each parameter has its own random stream, seeded by the seed and its name,
so the same seed draws the same samples and adding a parameter leaves the
others' draws unchanged. In the clay FMU `cohesion` and `youngs_modulus` are
the values at the mudline: the scene's increase with depth is kept (the FMU
has no parameter for the gradient), so a sample scales the surface value only.

One thread per run: each worker unpacks the FMU once and exports
RAYON_NUM_THREADS, which the FMU's solver pool follows (before the scene's
`simulation.threads`; without either it takes every core the process may
use); the thread count each run reports is in samples.csv.
With `--scheduler` the workers need numpy and fmpy; the FMU's bytes are sent
to them, so no shared file system is needed. The LocalCluster's workers run
without Dask's statistical profiler (a thread sampling the running task
every 10 ms); start a cluster's workers with
DASK_DISTRIBUTED__WORKER__PROFILE__ENABLED=False for the same.

    python examples/probabilistic_penetration.py examples/sweeps/sand.toml
    python examples/probabilistic_penetration.py examples/sweeps/clay.toml --workers 2
    python examples/probabilistic_penetration.py examples/sweeps/sand.toml --scheduler tcp://HOST:8786
    python examples/probabilistic_penetration.py examples/sweeps/sand.toml --serial --threads 2   # no Dask
"""

import argparse
import csv
import hashlib
import io
import math
import os
import pathlib
import re
import sys
import tempfile
import time
import zipfile
import zlib

import numpy as np

try:
    import tomllib
except ModuleNotFoundError:  # Python < 3.11
    import tomli as tomllib

ROOT = pathlib.Path(__file__).resolve().parents[1]
FMUS = {"sand": "Spudcan.fmu", "clay": "SpudcanClay.fmu"}
OUTPUTS = ["penetration_over_diameter", "resistance", "excess_pore_pressure_base"]
DISTRIBUTIONS = {
    "normal": ({"mean", "sd"}, {"min", "max"}),
    "lognormal": ({"mean", "sd"}, {"min", "max"}),
    "uniform": ({"min", "max"}, set()),
}
TOP_KEYS = {"fmu", "spacing_m", "velocity_m_s", "to", "samples", "seed", "grid_step", "step_s", "fixed", "parameters"}
QUANTILES = (10, 50, 90)


class SweepError(ValueError):
    """A sweep file that cannot run: the message names the key and what it may be."""


# ---- the sweep file ------------------------------------------------------


def _number(where, key, value, lo=None, hi=None, lo_open=False, integer=False):
    if isinstance(value, bool) or not isinstance(value, (int, float)) or (integer and not isinstance(value, int)):
        kind = "a whole number" if integer else "a number"
        raise SweepError(f"{where}{key} = {value!r}: must be {kind}")
    value = int(value) if integer else float(value)
    if not math.isfinite(value):
        raise SweepError(f"{where}{key} = {value!r}: must be finite")
    if lo is not None and (value <= lo if lo_open else value < lo):
        raise SweepError(f"{where}{key} = {value!r}: must be {'>' if lo_open else '>='} {lo}")
    if hi is not None and value > hi:
        raise SweepError(f"{where}{key} = {value!r}: must be <= {hi}")
    return value


def parse_distribution(name, spec, where=""):
    """One [parameters.NAME] table → {"distribution": ..., its numbers}, checked."""
    key = f"{where}parameters.{name}"
    if not isinstance(spec, dict):
        raise SweepError(f"{key}: must be a table with `distribution` = one of {', '.join(DISTRIBUTIONS)}")
    kind = spec.get("distribution")
    if kind not in DISTRIBUTIONS:
        raise SweepError(f"{key}.distribution = {kind!r}: must be one of {', '.join(DISTRIBUTIONS)}")
    needed, optional = DISTRIBUTIONS[kind]
    given = set(spec) - {"distribution"}
    if needed - given:
        raise SweepError(f"{key}: a {kind} distribution needs {', '.join(sorted(needed - given))}")
    if given - needed - optional:
        allowed = ", ".join(sorted(needed | optional))
        raise SweepError(f"{key}.{sorted(given - needed - optional)[0]}: not a key of a {kind} distribution "
                         f"(allowed: distribution, {allowed})")
    d = {"distribution": kind}
    for k in sorted(given):
        d[k] = _number(f"{key}.", k, spec[k])
    if kind in ("normal", "lognormal"):
        _number(f"{key}.", "sd", d["sd"], lo=0.0, lo_open=True)
    if kind == "lognormal":
        _number(f"{key}.", "mean", d["mean"], lo=0.0, lo_open=True)
    if "min" in d and "max" in d and not d["min"] < d["max"]:
        raise SweepError(f"{key}: min = {d['min']!r} must be below max = {d['max']!r}")
    return d


def load_sweep(path):
    """The sweep file at `path` → a dict of its settings (defaults filled, except the FMU's own ones)."""
    path = pathlib.Path(path)
    try:
        raw = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as e:
        raise SweepError(f"{path}: not TOML: {e}") from None
    return parse_sweep(raw, base=path.parent, where=f"{path}: ")


def parse_sweep(raw, base=ROOT, where=""):
    unknown = set(raw) - TOP_KEYS
    if unknown:
        raise SweepError(f"{where}{sorted(unknown)[0]}: not a key of a sweep file (allowed: {', '.join(sorted(TOP_KEYS))})")
    fmu = raw.get("fmu", "sand")
    if not isinstance(fmu, str) or not fmu:
        raise SweepError(f"{where}fmu = {fmu!r}: must be sand, clay or the path of an .fmu")
    if fmu in FMUS:
        target = pathlib.Path(os.environ.get("CARGO_TARGET_DIR") or ROOT / "target")
        fmu_path = (target if target.is_absolute() else ROOT / target) / "fmu" / FMUS[fmu]
    else:
        fmu_path = pathlib.Path(fmu) if pathlib.Path(fmu).is_absolute() else base / fmu
    s = {
        "fmu": str(fmu_path),
        "spacing_m": _number(where, "spacing_m", raw["spacing_m"], lo=0.0, lo_open=True) if "spacing_m" in raw else None,
        "velocity_m_s": (_number(where, "velocity_m_s", raw["velocity_m_s"], lo=0.0, lo_open=True)
                         if "velocity_m_s" in raw else None),
        "to": _number(where, "to", raw.get("to", 0.3), lo=0.0, lo_open=True, hi=5.0),
        "samples": _number(where, "samples", raw.get("samples", 8), lo=1, hi=100000, integer=True),
        "seed": _number(where, "seed", raw.get("seed", 1), lo=0, integer=True),
        "grid_step": _number(where, "grid_step", raw.get("grid_step", 0.01), lo=0.0, lo_open=True, hi=1.0),
        "step_s": _number(where, "step_s", raw.get("step_s", 0.1), lo=0.0, lo_open=True),
    }
    fixed = raw.get("fixed", {})
    if not isinstance(fixed, dict):
        raise SweepError(f"{where}fixed: must be a table of start values (NAME = value)")
    s["fixed"] = dict(fixed)
    params = raw.get("parameters")
    if not isinstance(params, dict) or not params:
        raise SweepError(f"{where}parameters: needs at least one [parameters.NAME] table with a distribution")
    s["parameters"] = {name: parse_distribution(name, spec, where) for name, spec in params.items()}
    both = set(s["fixed"]) & set(s["parameters"])
    if both:
        raise SweepError(f"{where}{sorted(both)[0]}: is in both [fixed] and [parameters]")
    return s


def check_against_model(sweep, md, where=""):
    """Every sampled name is a Real parameter of the FMU, every fixed one a parameter; spacing goes in spacing_m."""
    params = {v.name: v for v in md.modelVariables if v.causality == "parameter"}
    reals = sorted(n for n, v in params.items() if v.type == "Real" and n != "spacing")
    for name in sweep["parameters"]:
        if name == "spacing":
            raise SweepError(f"{where}parameters.spacing: the spacing is the top-level spacing_m, not sampled")
        if name not in reals:
            raise SweepError(f"{where}parameters.{name}: not a Real parameter of {md.modelName} "
                             f"(allowed: {', '.join(reals)})")
    for name in sweep["fixed"]:
        if name not in params or name == "spacing":
            allowed = ", ".join(sorted(n for n in params if n != "spacing"))
            raise SweepError(f"{where}fixed.{name}: not a parameter of {md.modelName} (allowed: {allowed})")


def draw(name, d, n, seed):
    """n values of one parameter, from its own stream: default_rng([seed, crc32(name)])."""
    rng = np.random.default_rng([seed, zlib.crc32(name.encode())])
    kind = d["distribution"]
    if kind == "uniform":
        return rng.uniform(d["min"], d["max"], n)
    if kind == "normal":
        mu, sigma = d["mean"], d["sd"]
        one = lambda k: rng.normal(mu, sigma, k)  # noqa: E731
    else:
        # the log's mean and sd that give the value's mean and sd
        s2 = math.log1p((d["sd"] / d["mean"]) ** 2)
        mu, sigma = math.log(d["mean"]) - 0.5 * s2, math.sqrt(s2)
        one = lambda k: rng.lognormal(mu, sigma, k)  # noqa: E731
    lo, hi = d.get("min", -math.inf), d.get("max", math.inf)
    out = np.empty(0)
    for _ in range(1000):
        x = one(n)
        out = np.concatenate([out, x[(x >= lo) & (x <= hi)]])
        if len(out) >= n:
            return out[:n]
    raise SweepError(f"parameters.{name}: min = {lo}, max = {hi} keep too little of the {kind} distribution "
                     f"(fewer than {n} of {1000 * n} draws inside)")


def draw_samples(sweep):
    """The sweep's samples: a list of {parameter: value}, the same for the same seed."""
    n, seed = sweep["samples"], sweep["seed"]
    columns = {name: draw(name, d, n, seed) for name, d in sweep["parameters"].items()}
    return [{name: float(columns[name][i]) for name in columns} for i in range(n)]


# ---- one run (on a worker) -----------------------------------------------

def unpacked(fmu_bytes):
    """This process's unpacked copy of the FMU: made by the process's first run and kept (in a Dask worker's own folder, which the worker removes when it closes)."""
    try:
        from distributed import get_worker

        parent = pathlib.Path(get_worker().local_directory)
    except (ImportError, ValueError):
        parent = pathlib.Path(tempfile.gettempdir())
    digest = hashlib.sha256(fmu_bytes).hexdigest()[:16]
    d = parent / f"mudline-fmu-{digest}-{os.getpid()}"
    if not (d / ".unpacked").is_file():
        with zipfile.ZipFile(io.BytesIO(fmu_bytes)) as z:
            z.extractall(d)
        (d / ".unpacked").write_text("")
        if parent == pathlib.Path(tempfile.gettempdir()):
            import atexit
            import shutil

            atexit.register(shutil.rmtree, d, True)
    return str(d)


def run_sample(index, fmu_bytes, start_values, velocity_m_s, to, step_s, threads=1):
    """Run sample `index` in velocity control to d/D = `to`; a dict with its curve or the FMU's error."""
    # the FMU's solver pool takes RAYON_NUM_THREADS threads
    os.environ["RAYON_NUM_THREADS"] = str(threads)
    from fmpy import read_model_description, simulate_fmu
    from fmpy.fmi2 import fmi2Warning

    t0, cpu0 = time.time(), time.process_time()
    messages, solver_threads = [], [None]

    def log(_env, _instance, status, _category, message):
        text = message.decode(errors="replace") if isinstance(message, bytes) else str(message)
        m = re.search(r"(\d+) solver threads", text)
        if m:
            solver_threads[0] = int(m.group(1))
        if status >= fmi2Warning:
            messages.append(text)

    result = {"index": index, "parameters": start_values, "threads": None, "message": ""}
    try:
        d = unpacked(fmu_bytes)
        md = read_model_description(d)
        diameter = float(next(v.start for v in md.modelVariables if v.name == "diameter"))
        diameter = float(start_values.get("diameter", diameter))
        # an upper bound (the widest section trails the tip by less than D/2):
        # the run stops at the first communication point past the target
        stop_time = (to + 0.5) * diameter / velocity_m_s + 1.0
        signal = np.array([(0.0, velocity_m_s, 0.0)],
                          dtype=[("time", np.float64), ("velocity", np.float64), ("load", np.float64)])

        def below_target(_time, recorder):
            k = [c[0] for c in recorder.cols].index("penetration_over_diameter")
            return not recorder.rows or recorder.rows[-1][k] < to

        # debug logging on: the FMU says how many solver threads it built
        r = simulate_fmu(d, model_description=md, start_time=0.0, stop_time=stop_time, output_interval=step_s,
                         input=signal, start_values=start_values, output=OUTPUTS, step_finished=below_target,
                         debug_logging=True, logger=log)
        dd = np.asarray(r["penetration_over_diameter"], dtype=float)
        result.update(ok=True, dd=dd, resistance_pa=np.asarray(r["resistance"], dtype=float),
                      excess_pa=np.asarray(r["excess_pore_pressure_base"], dtype=float))
        if dd[-1] < to:
            result.update(ok=False, message=f"stopped at d/D = {dd[-1]:.3f} before the target {to}")
    except Exception as e:  # the FMU's error status (FMPy raises) or a failed set-up
        fmu_said = "; ".join(messages)
        result.update(ok=False, message=f"{type(e).__name__}: {e}" + (f" | FMU: {fmu_said}" if fmu_said else ""))
    if messages and result["ok"]:
        result["message"] = "FMU warnings: " + "; ".join(messages)
    result["threads"] = solver_threads[0]
    result["wall_s"] = time.time() - t0
    # CPU of the whole process (the solver's pool threads too): the run's cost apart from other jobs' load
    result["cpu_s"] = time.process_time() - cpu0
    result["pid"] = os.getpid()
    return result


# ---- the sweep -----------------------------------------------------------


def start_values_of(sweep, sample):
    sv = dict(sweep["fixed"])
    if sweep["spacing_m"]:
        sv["spacing"] = sweep["spacing_m"]
    sv.update(sample)
    return sv


def _report(done, total, r, t0):
    if r["ok"]:
        what = f"d/D {r['dd'][-1]:.3f}, {r['resistance_pa'][-1] / 1e3:.0f} kPa"
    else:
        what = f"FAILED ({r['message'][:300]})"
    print(f"[{done}/{total}] sample {r['index']}: {what} ({r['wall_s']:.1f} s wall, {r['cpu_s']:.1f} s CPU, "
          f"{r['threads']} solver threads; "
          f"{time.time() - t0:.0f} s elapsed)", flush=True)


def run_sweep(sweep, samples, client=None, threads=1, progress=True):
    """Every sample through `run_sample`: on the Dask `client`'s cluster, or in this process when None.

    Returns the results in sample order and the wall time [s] of the runs.
    """
    velocity = sweep["velocity_m_s"]
    fmu_bytes = pathlib.Path(sweep["fmu"]).read_bytes()
    args = [(i, start_values_of(sweep, s)) for i, s in enumerate(samples)]
    t0 = time.time()
    results = []
    if client is None:
        for i, sv in args:
            results.append(run_sample(i, fmu_bytes, sv, velocity, sweep["to"], sweep["step_s"], threads))
            if progress:
                _report(len(results), len(args), results[-1], t0)
    else:
        from distributed import as_completed

        blob = client.scatter(fmu_bytes, broadcast=True)  # once per worker, not once per task
        futures = [client.submit(run_sample, i, blob, sv, velocity, sweep["to"], sweep["step_s"], threads,
                                 key=f"mudline-sample-{i}-{sweep['seed']}-{time.time_ns()}", pure=False)
                   for i, sv in args]
        index = {f.key: i for f, (i, _) in zip(futures, args)}
        for f in as_completed(futures):
            try:
                r = f.result()
            except Exception as e:  # the task itself failed, e.g. its worker died
                i = index[f.key]
                r = {"index": i, "parameters": args[i][1], "ok": False, "threads": None, "wall_s": math.nan,
                     "cpu_s": math.nan, "pid": None, "message": f"the Dask task failed: {type(e).__name__}: {e}"}
            results.append(r)
            if progress:
                _report(len(results), len(args), results[-1], t0)
    return sorted(results, key=lambda r: r["index"]), time.time() - t0


def common_grid(results, to, grid_step):
    """The d/D grid on which every finished curve is defined, from its first multiple of grid_step to `to`."""
    ok = [r for r in results if r["ok"]]
    if not ok:
        return np.empty(0)
    lo = max(float(r["dd"][0]) for r in ok)
    hi = min(to, min(float(r["dd"][-1]) for r in ok))
    k0, k1 = math.ceil(lo / grid_step - 1e-9), math.floor(hi / grid_step + 1e-9)
    return np.arange(k0, k1 + 1) * grid_step


def on_grid(r, grid):
    """A run's resistance and excess pore pressure interpolated onto the grid (d/D rises in velocity control)."""
    dd = r["dd"]
    keep = np.concatenate([[True], np.diff(dd) > 0])  # np.interp needs rising abscissae
    return (np.interp(grid, dd[keep], r["resistance_pa"][keep]),
            np.interp(grid, dd[keep], r["excess_pa"][keep]))


def quantile_curves(results, grid):
    """{"resistance": (P10, P50, P90) arrays, "excess": ...} over the finished runs, and the curves on the grid."""
    curves = {r["index"]: on_grid(r, grid) for r in results if r["ok"]}
    res = np.array([c[0] for c in curves.values()])
    exc = np.array([c[1] for c in curves.values()])
    q = {"resistance": np.percentile(res, QUANTILES, axis=0), "excess": np.percentile(exc, QUANTILES, axis=0)}
    return q, curves


def write_outputs(out, sweep, samples, results, grid, q, curves, title=""):
    out = pathlib.Path(out)
    out.mkdir(parents=True, exist_ok=True)
    names = list(sweep["parameters"])
    with open(out / "samples.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["sample"] + names + ["status", "wall_s", "cpu_s", "final_penetration_over_diameter", "solver_threads",
                                         "message"])
        for s, r in zip(samples, results):
            w.writerow([r["index"]] + [repr(s[n]) for n in names]
                       + ["ok" if r["ok"] else "failed", f"{r['wall_s']:.2f}", f"{r['cpu_s']:.2f}",
                          repr(float(r["dd"][-1])) if "dd" in r else "", r["threads"], r["message"]])
    with open(out / "curves.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["sample", "penetration_over_diameter", "resistance_pa", "excess_pore_pressure_pa"])
        for i, (res, exc) in curves.items():
            for x, a, b in zip(grid, res, exc):
                w.writerow([i, repr(float(x)), repr(float(a)), repr(float(b))])
    with open(out / "quantiles.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["penetration_over_diameter", "runs"]
                   + [f"resistance_p{p}_pa" for p in QUANTILES] + [f"excess_pore_pressure_p{p}_pa" for p in QUANTILES])
        for k, x in enumerate(grid):
            w.writerow([repr(float(x)), len(curves)] + [repr(float(v)) for v in q["resistance"][:, k]]
                       + [repr(float(v)) for v in q["excess"][:, k]])

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 5), sharey=True)
    for ax, key, label in ((axes[0], "resistance", "resistance [kPa]"),
                           (axes[1], "excess", "excess pore pressure below the base [kPa]")):
        for k, c in enumerate(curves.values()):
            ax.plot(c[0 if key == "resistance" else 1] / 1e3, grid, color="0.75", lw=0.7,
                    label="runs" if k == 0 else None)
        p10, p50, p90 = q[key] / 1e3
        ax.fill_betweenx(grid, p10, p90, alpha=0.3, label="P10-P90")
        ax.plot(p50, grid, lw=2, label="P50")
        if not np.any(q[key]):
            ax.text(0.5, 0.5, "zero in every run", transform=ax.transAxes, ha="center")
        ax.set_xlabel(label)
        ax.grid(True, alpha=0.3)
        ax.legend()
    axes[0].set_ylabel("d / D [-]")
    axes[0].set_ylim(grid[-1], grid[0])
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(out / "quantiles.png", dpi=120)
    plt.close(fig)


def local_client(workers=None):
    """A LocalCluster of single-threaded worker processes (one per core by default) and its client."""
    import dask.config
    from distributed import Client, LocalCluster

    workers = workers or os.cpu_count() or 1
    # the workers' statistical profiler samples the running task's stack every
    # 10 ms: CPU that the runs do not need
    dask.config.set({"distributed.worker.profile.enabled": False})
    cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None,
                           env={"RAYON_NUM_THREADS": "1"})
    return Client(cluster)


def sweep(path, out, client=None, threads=1, progress=True, overrides=None):
    """Load, check, draw, run and write one sweep; returns (sweep, samples, results, grid, quantiles, wall_s)."""
    from fmpy import read_model_description

    s = load_sweep(path)
    s.update({k: v for k, v in (overrides or {}).items() if v is not None})
    if not pathlib.Path(s["fmu"]).is_file():
        raise SweepError(f"{path}: fmu: {s['fmu']} does not exist (build it with `cargo run --release -p fmu-build`)")
    md = read_model_description(s["fmu"])
    check_against_model(s, md, where=f"{path}: ")
    if s["velocity_m_s"] is None:
        s["velocity_m_s"] = float(next(v.start for v in md.modelVariables if v.name == "velocity"))
    samples = draw_samples(s)
    if client is not None:
        # the workers unpickle run_sample by value, so they need not import this file
        if __name__ != "__main__":  # (__main__ is pickled by value anyway)
            import cloudpickle

            cloudpickle.register_pickle_by_value(sys.modules[__name__])
    where = "serial" if client is None else f"Dask ({len(client.scheduler_info()['workers'])} workers)"
    print(f"{s['fmu']}: {md.modelName}, {len(samples)} samples, spacing {s['spacing_m'] or 'of the scene'} m, "
          f"{s['velocity_m_s']} m/s to d/D = {s['to']}, {threads} solver thread(s) per run, {where}", flush=True)
    results, wall = run_sweep(s, samples, client, threads, progress)
    failed = [r for r in results if not r["ok"]]
    for r in failed:
        print(f"FAILED sample {r['index']} {r['parameters']}: {r['message']}", file=sys.stderr)
    ok = len(results) - len(failed)
    cpu = sum(r["cpu_s"] for r in results if math.isfinite(r["cpu_s"]))
    print(f"{ok} of {len(results)} runs finished in {wall:.1f} s wall ({cpu:.1f} s CPU in the runs): "
          f"{3600.0 * ok / wall:.0f} finished runs/hour", flush=True)
    if not ok:
        raise SystemExit("no run finished: no quantiles")
    grid = common_grid(results, s["to"], s["grid_step"])
    if len(grid) == 0:
        raise SystemExit(f"the finished runs share no d/D at a multiple of grid_step = {s['grid_step']}")
    q, curves = quantile_curves(results, grid)
    title = (f"{md.modelName}.fmu: P10 / P50 / P90 of {ok} runs ({len(failed)} failed), "
             f"{s['velocity_m_s']} m/s, spacing {s['spacing_m'] or 'of the scene'} m")
    write_outputs(out, s, samples, results, grid, q, curves, title)
    print(f"wrote {out}/quantiles.csv, curves.csv, samples.csv, quantiles.png", flush=True)
    return s, samples, results, grid, q, wall


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("sweep", help="the sweep file (TOML), e.g. examples/sweeps/sand.toml")
    ap.add_argument("--scheduler", help="address of a running Dask scheduler (default: a LocalCluster)")
    ap.add_argument("--workers", type=int, help="LocalCluster worker processes (default: one per core)")
    ap.add_argument("--serial", action="store_true", help="run the samples one after another in this process")
    ap.add_argument("--threads", type=int, default=1, help="solver threads per run (default 1)")
    ap.add_argument("--fmu", help="an FMU to run instead of the sweep file's")
    ap.add_argument("--spacing", type=float, help="particle spacing [m] instead of the sweep file's spacing_m")
    ap.add_argument("--velocity", type=float, help="downward speed [m/s] instead of the sweep file's velocity_m_s")
    ap.add_argument("--to", type=float, help="target d/D instead of the sweep file's")
    ap.add_argument("--samples", type=int, help="number of samples instead of the sweep file's")
    ap.add_argument("--out", default=str(ROOT / "out" / "probabilistic"), help="folder for the CSVs and the PNG")
    args = ap.parse_args(argv)
    for name in ("spacing", "velocity", "to"):
        v = getattr(args, name)
        if v is not None and not (math.isfinite(v) and v > 0):
            ap.error(f"--{name} = {v}: must be > 0")
    if args.samples is not None and args.samples < 1:
        ap.error(f"--samples = {args.samples}: must be >= 1")
    if not 1 <= args.threads <= 1024:
        ap.error(f"--threads = {args.threads}: must be in [1, 1024]")
    if args.workers is not None and args.workers < 1:
        ap.error(f"--workers = {args.workers}: must be >= 1")
    if args.serial and (args.scheduler or args.workers):
        ap.error("--serial runs in this process: it takes neither --scheduler nor --workers")
    overrides = {"fmu": str(pathlib.Path(args.fmu).resolve()) if args.fmu else None, "spacing_m": args.spacing,
                 "velocity_m_s": args.velocity, "to": args.to, "samples": args.samples}
    client = None
    try:
        if args.scheduler:
            from distributed import Client

            client = Client(args.scheduler)
        elif not args.serial:
            client = local_client(args.workers)
        sweep(args.sweep, args.out, client, args.threads, overrides=overrides)
    except SweepError as e:
        sys.exit(f"error: {e}")
    finally:
        if client is not None:
            cluster = client.cluster
            client.close()
            if cluster is not None and not args.scheduler:
                cluster.close()


if __name__ == "__main__":
    main()
