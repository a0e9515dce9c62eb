#!/usr/bin/env python3
"""Tests of what a newcomer meets first: `slcbench --version`, the exit-status table of the binary
and of every script (README.md, "Exit status"), scripts/export-csv, scripts/compare, and a
description on every property of results/schema.json.
  test_cli.py SLCBENCH [version|readme|exit_status|csv|compare|schema|backends ...]   (no part: all)
Exit 0: passed; 1: failed."""
import copy
import csv
import json
import os
import re
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
FIXTURE = ROOT / "tests" / "data" / "results" / "fixture.json"
PY = sys.executable
OK, FAILURE, USAGE, PARTIAL = 0, 1, 2, 3


def tiny(**changed):
    """`run` options of a configuration small enough to take a second on lavapipe, with CHANGED."""
    options = {"scene": "cornell-empty", "backend": "unculled", "resolution": "16x16", "rsm": 4, "frames": 1,
               "warmup": 0, **changed}
    return [x for k, v in options.items() for x in (f"--{k.replace('_', '-')}", v)] + ["--no-errors"]


def run(*args, env=None):
    return subprocess.run([str(a) for a in args], capture_output=True, text=True,
                          env=None if env is None else {**os.environ, **env})


def script(name, *args):
    return run(PY if name not in ("bench", "sweep-slurm", "setup") else "bash", ROOT / "scripts" / name, *args)


def expect(r, status, what, text=None):
    out = r.stdout + r.stderr
    assert r.returncode == status, f"{what}: exit {r.returncode}, expected {status}: {out[-800:]}"
    if text is not None:
        assert text in out, f"{what}: {text!r} not in {out[-800:]!r}"


def test_version(slcbench):
    r = run(slcbench, "--version")
    expect(r, OK, "--version")
    m = re.fullmatch(r"slcbench (\d+\.\d+\.\d+) \(commit (\S+)\)\n", r.stdout)
    assert m, f"--version printed {r.stdout!r}"
    with tempfile.TemporaryDirectory() as tmp:
        expect(run(slcbench, "run", *tiny(), "--out", Path(tmp) / "r.json"), OK, "a tiny run")
        commit = json.loads((Path(tmp) / "r.json").read_text())["tool"]["git_commit"]
    assert m.group(2) == commit, f"--version says commit {m.group(2)}, the record tool.git_commit {commit}"


def write_plan(folder, name, **fields):
    plan = {"scenes": ["cornell-empty"], "backends": ["unculled"], "resolutions": ["16x16"], "rsm": [4],
            "frames": 1, "warmup": 0, "errors": False, **fields}
    path = Path(folder) / name
    path.write_text(json.dumps(plan))
    return path


def test_exit_status(slcbench):
    with tempfile.TemporaryDirectory() as tmp:
        t = Path(tmp)
        out = t / "out.json"
        # 0: help; its usage line names slcbench, not the path it was started by, and it has the table.
        r = run(slcbench, "run", "--help")
        expect(r, OK, "run --help", "Usage: slcbench run")
        assert "Exit status: 0 ok; 1" in r.stdout and "3 partial results" in r.stdout, r.stdout[-400:]
        # 2: usage errors (CLI11's own codes 106 and 109 before) and bad input, nothing written.
        expect(run(slcbench), USAGE, "no subcommand", "A subcommand is required")
        expect(run(slcbench, "run", "--no-such-option"), USAGE, "an unknown option", "--no-such-option")
        expect(run(slcbench, "sweep", write_plan(t, "p.json")), USAGE, "sweep without --out", "--out")
        expect(run(slcbench, "run", *tiny(rsm=0), "--out", out), USAGE, "run --rsm 0", "--rsm: 0")
        expect(run(slcbench, "run", *tiny(device="nosuchgpu"), "--out", out), USAGE, "an absent device",
               "--device: nosuchgpu")
        bad_plan = t / "bad.json"
        bad_plan.write_text('{"scenes": ["cornell-empty"], "rsm": ["many"]}')
        expect(run(slcbench, "sweep", bad_plan, "--out", out), USAGE, "a bad plan", "bad.json")
        expect(run(slcbench, "merge", out, t / "absent.json"), USAGE, "merge of an absent file", "absent.json")
        assert not out.exists(), "bad input left a results file"
        # The old spelling of --bias-seeds works, with a note.
        expect(run(slcbench, "run", *tiny(seeds=0)), USAGE, "--seeds 0", "--bias-seeds: 0")
        expect(run(slcbench, "run", *tiny(seeds=1)), OK, "--seeds 1", "--seeds is deprecated")
        # 1: a run that fails on the device (a buffer past maxStorageBufferRange), nothing written.
        r = run(slcbench, "run", *tiny(rsm=4000), "--out", out)
        expect(r, FAILURE, "run past the device's limits", "maxStorageBufferRange")
        assert not out.exists(), "a failed run left a results file"
        # A sweep checks every configuration against the device's limits before its first GPU pass.
        r = run(slcbench, "sweep", write_plan(t, "large.json", rsm=[4, 4000]), "--out", out)
        expect(r, FAILURE, "a sweep past the device's limits", "maxStorageBufferRange")
        assert not out.exists(), "a sweep past the device's limits left a results file"
        # 3: a sweep that wrote its file with a failed run (the device lost in its second
        # configuration, README.md: SLC_INJECT_DEVICE_LOST); a merge with a shard missing.
        r = run(slcbench, "sweep", write_plan(t, "partial.json", rsm=[4, 8]), "--out", out,
                env={"SLC_INJECT_DEVICE_LOST": "|rsm8|"})
        expect(r, PARTIAL, "a sweep with a failed run", "1 runs failed")
        assert [x["status"] for x in json.loads(out.read_text())["runs"]] == ["ok", "failed"]
        two = write_plan(t, "two.json", scenes=["cornell-empty", "cornell-box"])
        for k in (1, 2):
            expect(run(slcbench, "sweep", two, "--shard", f"{k}/2", "--out", t / f"{k}.json"), OK, f"shard {k}/2")
        expect(run(slcbench, "merge", t / "m.json", t / "1.json"), PARTIAL, "a merge with a shard missing",
               "configurations missing")
        assert len(json.loads((t / "m.json").read_text())["missing"]) == 1
        expect(run(slcbench, "merge", t / "m.json", t / "1.json", t / "2.json"), OK, "a complete merge")
        # The scripts: 2 on bad input, 1 on a failed check, 0 ok.
        merged = t / "m.json"
        absent = t / "absent.json"
        for name in ("analyze", "report", "perf-check", "compare", "export-csv"):
            args = [absent, merged] if name in ("perf-check", "compare") else [absent]
            expect(script(name, *args), USAGE, f"{name} of an absent file", "absent.json")
        expect(script("perf-check", merged, merged), OK, "perf-check against itself")
        changed = json.loads(merged.read_text())
        changed["runs"][0]["vpls"]["generated"] += 1
        (t / "changed.json").write_text(json.dumps(changed))
        expect(script("perf-check", t / "changed.json", merged), FAILURE, "perf-check of a count change",
               "vpls.generated")
        expect(script("bench", "no-such-plan"), USAGE, "bench with an unknown plan", "no-such-plan")
        expect(script("sweep-slurm", absent, "--out", t / "slurm"), USAGE, "sweep-slurm with an absent plan")
        expect(script("sweep-slurm", two, "--out", t / "slurm", "--shards", "x"), USAGE, "sweep-slurm --shards x")
        expect(script("setup", "--no-such-option"), USAGE, "setup with an unknown option")


def flatten(d, prefix=""):
    """A record's fields as json_normalize names them, by a walk of its own (lists kept whole, an
    empty object gone)."""
    out = {}
    for k, v in d.items():
        if isinstance(v, dict):
            out.update(flatten(v, f"{prefix}{k}."))
        else:
            out[f"{prefix}{k}"] = v
    return out


def test_csv(slcbench):
    import pandas as pd
    doc = json.loads(FIXTURE.read_text())
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "runs.csv"
        expect(script("export-csv", FIXTURE, "--out", out), OK, "export-csv")
        with open(out, newline="") as f:
            rows = list(csv.DictReader(f))
        assert len(rows) == len(doc["runs"]), f"{len(rows)} rows for {len(doc['runs'])} runs"
        table = pd.read_csv(out)
    for row, run_ in zip(rows, doc["runs"]):
        fields = flatten({"tool": doc["tool"], "device": run_.get("device", doc["device"]), **run_})
        assert set(fields) <= set(row), f"columns missing: {sorted(set(fields) - set(row))[:5]}"
        for name, value in fields.items():
            cell = row[name]
            if value is None:
                assert cell == "", f"{name}: {cell!r} for null"
            elif isinstance(value, (list, dict)):
                assert json.loads(cell) == value, f"{name}: {cell[:80]!r} is not {value!r}"
            elif isinstance(value, bool):
                assert cell == str(value), f"{name}: {cell!r} for {value}"
            elif isinstance(value, (int, float)):
                assert float(cell) == value, f"{name}: {cell!r} is not {value!r} (a round trip must be exact)"
            else:
                assert cell == value, f"{name}: {cell!r} is not {value!r}"
    # The round trip: read back, the table is json_normalize's of the same records.
    expected = pd.json_normalize([{"tool": doc["tool"], "device": r.get("device", doc["device"]), **r}
                                  for r in doc["runs"]], sep=".")
    assert list(table.columns) == list(expected.columns), "the columns are not json_normalize's, in its order"
    for name in ("times_ms.backend.median", "stats.vpls_per_pixel", "error.indirect.rmse", "parameters.rsm"):
        got, want = table[name].tolist(), expected[name].tolist()
        assert all((g == w) or (g != g and w != w) for g, w in zip(got, want)), f"{name}: {got[:3]} vs {want[:3]}"


def scaled_times(doc, factor):
    out = copy.deepcopy(doc)
    for r in out["runs"]:
        for t in r.get("times_ms", {}).values():
            for k in ("median", "min", "max"):
                t[k] *= factor
            for k in ("repeats", "interval"):
                if k in t:
                    t[k] = [v * factor for v in t[k]]
    return out


def test_compare(slcbench):
    doc = json.loads(FIXTURE.read_text())
    b = scaled_times(doc, 2.0)
    first = next(r for r in b["runs"] if r.get("status") == "ok" and r.get("stats"))
    first["stats"]["vpls_per_pixel"] += 1.5
    with tempfile.TemporaryDirectory() as tmp:
        b_path, table = Path(tmp) / "b.json", Path(tmp) / "compare.csv"
        b_path.write_text(json.dumps(b))
        r = script("compare", FIXTURE, b_path, "--csv", table)
        expect(r, OK, "compare")
        with open(table, newline="") as f:
            rows = list(csv.DictReader(f))
    ok = [r for r in doc["runs"] if r.get("status") == "ok"]
    configurations = {(x["scene"], x["backend"], json.dumps(x.get("parameters"), sort_keys=True)) for x in doc["runs"]}
    assert len(rows) == len(configurations), f"{len(rows)} rows for {len(configurations)} configurations"
    failed = [row for row in rows if row["status"] != "ok"]
    assert [row["status"] for row in failed] == ["failed in A and B"], [row["status"] for row in failed]
    assert failed[0]["backend_ratio"] == "", "a failed run got a ratio"
    rows = [row for row in rows if row["status"] == "ok"]
    for row in rows:
        ratio, low, high = (float(row[f"backend_ratio{s}"]) for s in ("", "_low", "_high"))
        assert abs(ratio - 2.0) < 1e-12, f"{row['configuration']}: ratio {ratio}, times were doubled"
        assert low <= 2.0 <= high and high > low, f"{row['configuration']}: interval [{low}, {high}]"
        assert row["backend_verdict"] == ("slower" if low > 1 else "~")
    # The interval is [B min / A max, B max / A min] for a single record: over its repeats' medians
    # where it has 3 or more (as the report), else over its timed frames.
    a0 = ok[0]["times_ms"]["backend"]
    low0, high0 = (min(a0["repeats"]), max(a0["repeats"])) if len(a0.get("repeats", [])) >= 3 else (a0["min"], a0["max"])
    row0 = rows[0]
    assert abs(float(row0["backend_ratio_low"]) - 2 * low0 / high0) < 1e-12, row0
    assert abs(float(row0["backend_ratio_high"]) - 2 * high0 / low0) < 1e-12, row0
    changed = [row for row in rows if row["vpls_per_pixel_a"] != row["vpls_per_pixel_b"]]
    assert len(changed) == 1 and abs(float(changed[0]["vpls_per_pixel_b"]) - float(changed[0]["vpls_per_pixel_a"])
                                     - 1.5) < 1e-9, "the one VPLs/pixel change is not reported alone"
    assert "+1.5" in r.stdout, r.stdout[-600:]


def undescribed(schema):
    """Paths of the properties of SCHEMA without a description ("if" conditions declare nothing)."""
    out = []

    def walk(node, path):
        if not isinstance(node, dict):
            return
        for name, prop in node.get("properties", {}).items():
            where = f"{path}.{name}" if path else name
            if not (isinstance(prop, dict) and str(prop.get("description", "")).strip()):
                out.append(where)
            walk(prop, where)
        for key in ("items", "additionalProperties", "then", "else"):
            walk(node.get(key), path + "[]" if key == "items" else path)
        for key in ("anyOf", "oneOf", "allOf"):
            for sub in node.get(key, []):
                walk(sub, path)
        for name, sub in node.get("$defs", {}).items():
            walk(sub, f"$defs.{name}")

    walk(schema, "")
    return out


def test_schema(slcbench):
    schema = json.loads((ROOT / "results" / "schema.json").read_text())
    missing = undescribed(schema)
    assert not missing, f"{len(missing)} schema properties without a description: {', '.join(missing[:10])}"
    planted = copy.deepcopy(schema)
    del planted["properties"]["plan"]["properties"]["path"]["description"]
    assert undescribed(planted) == ["plan.path"], "the check misses a property without a description"


def test_readme(slcbench):
    """The README's custom scene is complete, and its table is the one `run` prints."""
    readme = (ROOT / "README.md").read_text()
    scene = readme.split("## Your own scene", 1)[1].split("```json\n", 1)[1].split("```", 1)[0]
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "my-scene.json"
        path.write_text(scene)
        r = run(slcbench, "run", *tiny(scene=path, backend="all", rsm=8))
        expect(r, OK, "the README's scene")
    header = r.stdout.splitlines()[0]
    assert header in readme.splitlines()[:15], f"the README's first screen lacks the table header {header!r}"
    assert len(r.stdout.splitlines()) == 6, r.stdout


def test_backends(slcbench):
    """`slcbench backends --json`, the scripts' one list of backends: every backend `run --backend`
    accepts, in registry order, each with its kind and its own rows of the parameter table; the copy
    that scripts/slcreport reads where no binary is built is the same list."""
    r = run(slcbench, "backends", "--json")
    expect(r, OK, "backends --json")
    listed = json.loads(r.stdout)
    names = [b["name"] for b in listed]
    choices = re.search(r"--backend (\S+)", run(slcbench, "run", "--help").stdout).group(1).split("|")
    assert names + ["all"] == choices, f"backends lists {names}, run --backend takes {choices}"
    kinds = [b["kind"] for b in listed]
    assert kinds.count("exact") == 1 and kinds.count("unculled") == 1, kinds
    assert set(kinds) == {"exact", "unculled", "culling"}, kinds
    own = sorted(k for b in listed for k in b["parameters"])
    table = sorted(p["key"] for p in json.loads(run(slcbench, "parameters").stdout) if p["owner"] == "backend")
    assert own == table, f"the backends' own parameters {own}, the table's backend rows {table}"
    snapshot = ROOT / "scripts" / "slcreport" / "backends.json"
    assert json.loads(snapshot.read_text()) == listed, \
        f"{snapshot} is not the binary's list: slcbench backends --json > {snapshot.relative_to(ROOT)}"
    r = run(slcbench, "backends")
    expect(r, OK, "backends")
    assert [line.split()[:2] for line in r.stdout.splitlines()] == [[b["name"], b["kind"]] for b in listed], r.stdout


TESTS = {"version": test_version, "readme": test_readme, "exit_status": test_exit_status, "csv": test_csv, "compare": test_compare,
         "schema": test_schema, "backends": test_backends}


def main(argv):
    slcbench, names = argv[0], argv[1:]
    status = 0
    for name in names or TESTS:
        try:
            TESTS[name](slcbench)
        except Exception as e:  # an assertion, or a crash on what a script wrote
            print(f"test_cli: FAIL {name}: {type(e).__name__}: {e}")
            status = 1
            continue
        print(f"test_cli: ok {name}")
    return status


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
