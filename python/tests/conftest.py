"""Shared helpers of the Python package's tests: the repository root and the command-line
program they compare with (``target/release/kanegen``, or ``$KANEGEN_BIN``)."""

from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path
from typing import Any, List

import pytest

ROOT = Path(__file__).resolve().parents[2]


def kanegen_bin() -> Path:
    given = os.environ.get("KANEGEN_BIN")
    path = Path(given) if given else ROOT / "target" / "release" / "kanegen"
    if not path.exists():
        pytest.fail(f"the command-line program {path} is missing: run `cargo build --release` first")
    return path


def cli(*args: str) -> str:
    """Runs ``kanegen ARGS`` in the repository root; its standard output."""
    done = subprocess.run(
        [str(kanegen_bin()), *args], cwd=ROOT, capture_output=True, text=True, check=False
    )
    if done.returncode != 0:
        raise AssertionError(f"kanegen {' '.join(args)} failed: {done.stderr}")
    return done.stdout


def cli_json(*args: str) -> Any:
    return json.loads(cli(*args, "--json"))


def vector(values: List[float]) -> str:
    return ",".join(repr(float(v)) for v in values)


@pytest.fixture(autouse=True)
def in_root(monkeypatch: pytest.MonkeyPatch) -> None:
    """Every test runs in the repository root (scenario names and model paths are
    relative to it, as for the command line)."""
    monkeypatch.chdir(ROOT)
