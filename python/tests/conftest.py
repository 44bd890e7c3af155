"""Fixtures of the Python package's tests: the shared meshes (../shared/meshes beside the
clone) and the `alof` command-line tool built by cargo, both needed for the round trips.

Where either is missing the tests that need it are skipped with a visible reason, unless
ALOF_REQUIRE_MESHES=1 (set by .ci/run), which turns the skip into a failure.
"""

import os
import pathlib
import subprocess

import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]
MESHES = REPO.parent / "shared" / "meshes"
MESH_SUFFIXES = (".obj", ".off", ".ply", ".stl", ".obj.gz", ".stl.gz", ".ply.gz", ".off.gz")


def _missing(what: str):
    if os.environ.get("ALOF_REQUIRE_MESHES") == "1":
        pytest.fail(f"{what} (ALOF_REQUIRE_MESHES=1 makes this a failure)")
    pytest.skip(f"SKIPPED: {what}")


def shared_mesh_names():
    """The shared meshes' file names (empty where the folder is missing)."""
    if not MESHES.is_dir():
        return []
    return sorted(p.name for p in MESHES.iterdir() if p.name.lower().endswith(MESH_SUFFIXES))


@pytest.fixture(scope="session")
def meshes() -> pathlib.Path:
    if not MESHES.is_dir():
        _missing(f"the shared meshes are missing: expected {MESHES}")
    return MESHES


@pytest.fixture(scope="session")
def cli() -> pathlib.Path:
    """The `alof` binary: $ALOF_CLI, or target/release/alof of the clone (built by
    `cargo build --release -p alof-cli` or the README's test command)."""
    path = pathlib.Path(os.environ.get("ALOF_CLI", REPO / "target" / "release" / "alof"))
    if not path.is_file():
        _missing(f"the alof CLI is missing: expected {path} (cargo build --release -p alof-cli)")
    out = subprocess.run([str(path), "--version"], capture_output=True, text=True, check=True)
    assert out.stdout.startswith("alof "), out.stdout
    return path
