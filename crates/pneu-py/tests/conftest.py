"""Shared fixtures: the repository root and the Rust CLI's JSON output."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[3]


def _cli(*args: str) -> dict:
    """Run the Rust `pneu` command from the repository root, parse its JSON.

    Uses ``cargo run --release -q -- ...`` (scripts/python-test.sh builds the
    binary beforehand, so this only checks that it is up to date)."""
    cargo = shutil.which("cargo")
    if cargo is None:
        if os.environ.get("PNEU_ALLOW_NO_CARGO"):
            pytest.skip("cargo not found (PNEU_ALLOW_NO_CARGO set)")
        pytest.fail("cargo not found: the CLI parity tests need the Rust toolchain")
    if not (ROOT / "Cargo.toml").exists():
        pytest.fail(f"repository root not found at {ROOT}")
    out = subprocess.run(
        [cargo, "run", "--release", "-q", "--", *args, "--format", "json"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=900,
    )
    if out.returncode != 0:
        raise AssertionError(f"pneu CLI failed ({out.returncode}):\n{out.stderr}")
    return json.loads(out.stdout)


@pytest.fixture(scope="session")
def repo_root() -> Path:
    return ROOT


@pytest.fixture(scope="session")
def cli_sine_diarc() -> dict:
    """`pneu --scenario sine-0.25 --controller diarc --seed 1 --format json`."""
    return _cli("--scenario", "sine-0.25", "--controller", "diarc", "--seed", "1")


@pytest.fixture(scope="session")
def cli_suite() -> dict:
    """Three scenarios (plain, point-to-point, load step) x three controllers,
    seed 7."""
    return _cli(
        "--scenario", "sine-0.5",
        "--scenario", "smooth-step",
        "--scenario", "disturbance",
        "--controller", "diarc",
        "--controller", "diarc-uncoupled",
        "--controller", "pid",
        "--seed", "7",
    )
