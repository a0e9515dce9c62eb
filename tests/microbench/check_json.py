"""Smoke test of a microbenchmark binary: run it with --benchmark_format=json and the given
arguments; it must exit 0 and print JSON whose "benchmarks" is non-empty and error-free.
Usage: check_json.py BINARY [ARGS...]"""
import json
import subprocess
import sys

run = subprocess.run([sys.argv[1], "--benchmark_format=json", *sys.argv[2:]], stdout=subprocess.PIPE)
if run.returncode != 0:
    sys.exit(f"{sys.argv[1]} exited with {run.returncode}")
d = json.loads(run.stdout)
benchmarks = d["benchmarks"]
assert benchmarks, "no benchmarks ran"
errors = [(b["name"], b.get("error_message")) for b in benchmarks if b.get("error_occurred")]
assert not errors, f"benchmarks failed: {errors}"
for key in ("host_name", "executable"):
    assert key in d["context"], f"context lacks {key}"
print(f"{len(benchmarks)} benchmarks: " + ", ".join(b["name"] for b in benchmarks))
