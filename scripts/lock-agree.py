#!/usr/bin/env python3
"""Checks that python/Cargo.lock (the Python package's own workspace) locks every crate it
shares with the main workspace's Cargo.lock at a version that Cargo.lock has too (Cargo.lock
may hold more, e.g. the older faer of an optional benchmark peer), so that `pip install
./python` builds the same library (faer, pulp, gemm, ...) as `cargo build`: the Python
package's maps are the CLI's bit for bit only then. Exit code 1 names the crates that differ
and what to do."""

import pathlib
import sys
import tomllib

root = pathlib.Path(__file__).resolve().parents[1]


def versions(path):
    with open(path, "rb") as f:
        lock = tomllib.load(f)
    out = {}
    for p in lock.get("package", []):
        out.setdefault(p["name"], set()).add(p["version"])
    return out


main, python = versions(root / "Cargo.lock"), versions(root / "python" / "Cargo.lock")
differ = sorted(n for n in main.keys() & python.keys() if not python[n] <= main[n])
if differ:
    for n in differ:
        print(f"{n}: Cargo.lock {sorted(main[n])}, python/Cargo.lock {sorted(python[n])}")
    print(
        "python/Cargo.lock disagrees with Cargo.lock: copy Cargo.lock over it and run "
        "`cargo build --manifest-path python/Cargo.toml` (cargo keeps the copied versions)",
        file=sys.stderr,
    )
    sys.exit(1)
print(f"python/Cargo.lock agrees with Cargo.lock on all {len(main.keys() & python.keys())} shared crates")
