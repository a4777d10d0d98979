"""Shared fixtures of the Python tests: the built Spudcan.fmu (sand) and
SpudcanClay.fmu (clay), unpacked once, and the release `mudline` binary."""

import os
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


def target_dir() -> pathlib.Path:
    """Cargo's target directory (CARGO_TARGET_DIR, relative to the workspace, or target/)."""
    target = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    return target if target.is_absolute() else ROOT / target


def fmu_path(name="Spudcan.fmu") -> pathlib.Path:
    if name == "Spudcan.fmu" and os.environ.get("SPUDCAN_FMU"):
        return pathlib.Path(os.environ["SPUDCAN_FMU"])
    return target_dir() / "fmu" / name


def _built(name):
    p = fmu_path(name)
    if not p.is_file():
        pytest.fail(f"{p} does not exist: build it with `cargo run --release -p fmu-build`")
    return str(p)


@pytest.fixture(scope="session")
def fmu() -> str:
    return _built("Spudcan.fmu")


@pytest.fixture(scope="session")
def clay_fmu() -> str:
    return _built("SpudcanClay.fmu")


@pytest.fixture(scope="session")
def unzipped(fmu, tmp_path_factory) -> str:
    from fmpy import extract

    return extract(fmu, unzipdir=str(tmp_path_factory.mktemp("spudcan_fmu")))


@pytest.fixture(scope="session")
def mudline() -> str:
    """The release build of the `mudline` command line."""
    p = target_dir() / "release" / "mudline"
    if not p.is_file():
        pytest.fail(f"{p} does not exist: build it with `cargo build --release`")
    return str(p)
