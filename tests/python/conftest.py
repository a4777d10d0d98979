"""Shared fixtures of the FMU tests: the built Spudcan.fmu (sand) and
SpudcanClay.fmu (clay), unpacked once."""

import os
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


def fmu_path(name="Spudcan.fmu") -> pathlib.Path:
    if name == "Spudcan.fmu" and os.environ.get("SPUDCAN_FMU"):
        return pathlib.Path(os.environ["SPUDCAN_FMU"])
    target = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    if not target.is_absolute():
        target = ROOT / target
    return target / "fmu" / name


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
