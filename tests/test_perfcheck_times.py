"""scripts/perf-check --times advisory: a time ratio over its limit is reported, not a failure,
while a count or error change still fails; without it (strict) the same ratio fails.
   tests/test_perfcheck_times.py     (exit 0 passed, 1 failed)"""
import copy
import json
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
BASELINE = ROOT / "results" / "baseline" / "quick-lavapipe.json"


def perf_check(new, *args):
    return subprocess.run([sys.executable, str(ROOT / "scripts" / "perf-check"), str(new), str(BASELINE), *args],
                          capture_output=True, text=True)


def main():
    base = json.loads(BASELINE.read_text())
    culled = next(r for r in base["runs"] if r["backend"] not in ("reference", "unculled") and r["status"] == "ok")
    with tempfile.TemporaryDirectory() as tmp:
        slow = copy.deepcopy(base)  # one culling run 10x slower than in the baseline, nothing else changed
        run = next(r for r in slow["runs"] if r["config_id"] == culled["config_id"] and r["backend"] == culled["backend"])
        run["times_ms"]["frame"]["min"] *= 10
        slow_path = Path(tmp) / "slow.json"
        slow_path.write_text(json.dumps(slow))
        changed = copy.deepcopy(slow)  # and a count changed as well
        run = next(r for r in changed["runs"] if r["config_id"] == culled["config_id"] and r["backend"] == culled["backend"])
        run["vpls"]["generated"] += 1
        changed_path = Path(tmp) / "changed.json"
        changed_path.write_text(json.dumps(changed))

        checks = []
        r = perf_check(slow_path, "--ratio-factor", "2.5")
        checks.append(("strict: a 10x slower ratio fails", r.returncode == 1 and "FAIL" in r.stdout))
        r = perf_check(slow_path, "--ratio-factor", "2.5", "--times", "advisory")
        checks.append(("advisory: the same ratio is reported, exit 0",
                       r.returncode == 0 and "slow (advisory)" in r.stdout and "FAIL" not in r.stdout))
        r = perf_check(changed_path, "--ratio-factor", "2.5", "--times", "advisory")
        checks.append(("advisory: a count change still fails", r.returncode == 1 and "vpls.generated" in r.stdout))
    for what, ok in checks:
        print(f"{'ok  ' if ok else 'FAIL'} {what}")
    return 0 if all(ok for _, ok in checks) else 1


if __name__ == "__main__":
    sys.exit(main())
