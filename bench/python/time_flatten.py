"""One timed call of the Python package, for `alof-bench bench-python`.

Usage: python time_flatten.py MESH

Reads MESH with `alof.read` (not timed), makes one untimed call (so that the interpreter
is as warm as `alof-bench`'s process is after its first round: the thread pool started, the
allocator's pages mapped), then times `alof.flatten(V, F)` once with `time.perf_counter`
around the call only (array conversion, the solve, the report and the
result arrays: everything a user's call costs; no interpreter start-up, import or file I/O),
and prints one JSON line: {"seconds": ..., "l2": ..., "uv_rows": ...}.
"""

import json
import sys
import time

import alof


def main() -> None:
    V, F = alof.read(sys.argv[1])
    alof.flatten(V, F)
    start = time.perf_counter()
    m = alof.flatten(V, F)
    seconds = time.perf_counter() - start
    print(json.dumps({"seconds": seconds, "l2": m.distortion["l2"], "uv_rows": len(m.uv)}))


if __name__ == "__main__":
    main()
