"""Shared fixtures: the `flatsense` command (the release binary) and float comparison by value.

The command is `target/release/flatsense` of this repository (under `CARGO_TARGET_DIR` when
that is set), built with `cargo build --release -p flatsense-cli` when it is missing;
`FLATSENSE_CLI` names another.
"""

import json
import os
import subprocess
from pathlib import Path

import pytest

from compare import REPO


@pytest.fixture(scope="session")
def cli():
    """A function running `flatsense ARGS...`: returns (exit code, stdout, stderr)."""
    target = Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
    binary = Path(os.environ.get("FLATSENSE_CLI", target / "release" / "flatsense"))
    if not binary.exists():
        subprocess.run(["cargo", "build", "--release", "-p", "flatsense-cli"], cwd=REPO, check=True)

    def run(*args):
        done = subprocess.run([str(binary), *map(str, args)], capture_output=True, text=True, cwd=REPO)
        return done.returncode, done.stdout, done.stderr

    return run


@pytest.fixture(scope="session")
def cli_json(cli):
    """A function running `flatsense ARGS... --json` and parsing its output."""

    def run(*args):
        code, out, err = cli(*args, "--json")
        assert code == 0, err
        return json.loads(out)

    return run
