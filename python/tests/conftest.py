"""Shared fixtures: the repository's paths and the `rivet` command built by `cargo build --release`."""

import json
import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
GOLDEN_TASK = ROOT / "tests" / "data" / "golden" / "task.toml"


def rivet_binary() -> pathlib.Path:
    path = pathlib.Path(os.environ.get("RIVET_BIN", ROOT / "target" / "release" / "rivet"))
    if not path.exists():
        pytest.skip(f"the rivet command is not built ({path}); run `cargo build --release`")
    return path


def run_cli(*args: str) -> subprocess.CompletedProcess:
    done = subprocess.run([str(rivet_binary()), *args], cwd=ROOT, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    return done


def timeless(value):
    """A document with its timing fields blanked (`timing`, `seconds`, every key ending in `_s`)."""
    if isinstance(value, dict):
        return {k: None if (k == "timing" or k == "seconds" or k.endswith("_s")) else timeless(v) for k, v in value.items()}
    if isinstance(value, list):
        return [timeless(v) for v in value]
    return value


def read_json(path) -> dict:
    with open(path) as f:
        return json.load(f)
