"""Shared pieces of the Python test suite: the repository root, the command
line binary the results are compared with, and a runner for it."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path
from typing import List

import pytest

ROOT = Path(__file__).resolve().parents[2]


def cli_path() -> Path:
    """The `esosmc` binary: $ESOSMC_CLI, else target/release, else target/debug."""
    env = os.environ.get("ESOSMC_CLI")
    if env:
        return Path(env)
    for profile in ("release", "debug"):
        p = ROOT / "target" / profile / "esosmc"
        if p.exists():
            return p
    pytest.skip("no esosmc binary: build it with `cargo build --release` or set ESOSMC_CLI")
    raise AssertionError("unreachable")


def cli(args: List[str]) -> subprocess.CompletedProcess:
    """Runs `esosmc ARGS` in the repository root; its output as bytes."""
    env = {k: v for k, v in os.environ.items() if k != "RAYON_NUM_THREADS"}
    return subprocess.run(
        [str(cli_path()), *args], cwd=ROOT, capture_output=True, env=env, check=False
    )


def cli_error(args: List[str]) -> tuple:
    """The exit code and the message of a failing `esosmc ARGS` (stderr
    without its `esosmc: error: ` prefix and final newline)."""
    out = cli(args)
    text = out.stderr.decode()
    prefix = "esosmc: error: "
    assert text.startswith(prefix), text
    return out.returncode, text[len(prefix):].rstrip("\n")


@pytest.fixture(autouse=True)
def in_root(monkeypatch: pytest.MonkeyPatch) -> None:
    """Every test runs in the repository root (scenario paths relative to it,
    as the command line is given them)."""
    monkeypatch.chdir(ROOT)
