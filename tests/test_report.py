#!/usr/bin/env python3
"""Tests of results/schema.json, scripts/report and scripts/perf-check on tests/data/results/.
  test_report.py [schema|report|browser|perfcheck ...]   (no argument: all)
Exit 0: passed; 1: failed; 77: skipped (browser: no chromium)."""
import copy
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import jsonschema

ROOT = Path(__file__).resolve().parent.parent
DATA = ROOT / "tests" / "data" / "results"
FIXTURE = DATA / "fixture.json"
SCHEMA = json.loads((ROOT / "results" / "schema.json").read_text())
PY = sys.executable
SKIP = 77
# Figures the fixture calls for: bounds, error, VPL count, per-frame (2 scenes), temporal; and one
# image grid: the exact reference + (indirect, error, counts) x 5 backends.
EXPECTED_IMAGES = 6 + 1 + 3 * 5
SECTIONS = ["device", "times", "bounds", "error", "vplcount", "images", "frames", "temporal"]


def fixture():
    return json.loads(FIXTURE.read_text())


def write(folder, name, doc):
    p = Path(folder) / name
    p.write_text(doc if isinstance(doc, str) else json.dumps(doc))
    return p


def report(*args):
    return subprocess.run([PY, str(ROOT / "scripts" / "report"), *map(str, args)], capture_output=True, text=True)


def perf_check(*args):
    return subprocess.run([PY, str(ROOT / "scripts" / "perf-check"), *map(str, args)], capture_output=True, text=True)


def test_schema():
    v = jsonschema.Draft202012Validator(SCHEMA)
    jsonschema.Draft202012Validator.check_schema(SCHEMA)
    doc = fixture()
    errors = list(v.iter_errors(doc))
    assert not errors, f"fixture invalid: {errors[0].message} at {list(errors[0].absolute_path)}"

    def broken(change, what):
        d = copy.deepcopy(doc)
        change(d)
        assert not v.is_valid(d), f"schema accepts {what}"

    broken(lambda d: d.pop("device"), "a file without device")
    broken(lambda d: d["tool"].pop("git_commit"), "a tool without git_commit")
    broken(lambda d: d["runs"][0].pop("times_ms"), "a run without times_ms")
    broken(lambda d: d["runs"][0]["times_ms"].pop("backend"), "times_ms without backend")
    broken(lambda d: d["runs"][0]["vpls"].pop("generated"), "vpls without generated")
    broken(lambda d: d["runs"][0]["parameters"].pop("error_bound"), "parameters without error_bound")
    broken(lambda d: d["runs"][0]["times_ms"]["backend"].update(median="1.5"), "a string time")
    broken(lambda d: d["runs"][0]["vpls"].update(generated=1.5), "a fractional count")
    broken(lambda d: d["runs"][0].update(status="great"), "an unknown status")
    broken(lambda d: d["runs"][0]["parameters"].update(bounds="box"), "unknown bounds")
    broken(lambda d: d["runs"][0]["error"]["indirect"].pop("rmse"), "an error without rmse")
    broken(lambda d: d["runs"][0]["stats"].update(vpls_per_pixel=-1), "negative VPLs/pixel")
    broken(lambda d: d["runs"][0]["images"].update(indirect=3), "a non-string image path")
    broken(lambda d: d.update(schema_version=2), "schema_version 2")
    broken(lambda d: d["runs"][0]["times_ms"].update(gbuffer={"median": 1}), "a pass without min/max")

    def ok(change, what):
        d = copy.deepcopy(doc)
        change(d)
        assert v.is_valid(d), f"schema rejects {what}"

    ok(lambda d: d["runs"][0].pop("stats"), "a run without stats (backend cannot count)")
    ok(lambda d: d["runs"][0].pop("error"), "a run without error (--no-errors)")
    ok(lambda d: d["runs"][0].update(extra_field={"x": 1}), "an added field")
    ok(lambda d: d["runs"][0]["error"]["indirect"].update(rmse=None), "a NaN (null) error")
    ok(lambda d: d.update(runs=[{"scene": "s", "backend": "tiled", "status": "failed", "error_message": "lost device",
                                 "config_id": "s/tiled/1"}]), "a failed run record (sweep)")
    broken(lambda d: d.update(runs=[{"scene": "s", "backend": "tiled", "status": "ok"}]), "an ok run with no data")


def test_report():
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "rep"
        r = report(FIXTURE, "--out", out)
        assert r.returncode == 0, r.stderr
        page = (out / "report.html").read_text()
        md = (out / "report.md").read_text()
        for s in SECTIONS:
            assert f'id="{s}"' in page, f"section {s} missing"
        n = len(re.findall(r"<img ", page))
        assert n == EXPECTED_IMAGES, f"{n} images in the page, expected {EXPECTED_IMAGES}"
        assert len(re.findall(r'src="data:image/png;base64,', page)) == n, "an image is not embedded"
        assert 'src="' not in page.replace('src="data:', ""), "the page refers to an outside file"
        pngs = re.findall(r"!\[[^\]]*\]\(([^)]+\.png)\)", md)
        assert len(pngs) == EXPECTED_IMAGES, f"{len(pngs)} images in report.md"
        for p in pngs:
            assert (out / p).is_file(), f"report.md refers to a missing {p}"
        for text in ["53.6", "17.5", "x tiled", "overflow", "llvmpipe", "4b7aec661ecb", "Reinhard"]:
            assert text in page, f"{text!r} not in the page"
        assert "No runs " not in page, "a section of the fixture reported absent data"
        # A second run replaces the report.
        assert report(FIXTURE, "--out", out).returncode == 0

        # Degrades: one run, no images, stats, errors or times in most sections.
        d = fixture()
        run = d["runs"][0]
        for k in ("stats", "error", "temporal"):
            run.pop(k, None)
        run["images"] = {}
        d["runs"] = [run]
        r = report(write(tmp, "thin.json", d), "--out", Path(tmp) / "thin")
        assert r.returncode == 0, r.stderr
        thin = (Path(tmp) / "thin" / "report.html").read_text()
        assert thin.count("No runs ") >= 6, "sections without data did not say so"
        d["runs"] = []
        r = report(write(tmp, "empty.json", d), "--out", Path(tmp) / "empty")
        assert r.returncode == 0, r.stderr

        # Bad input: one message naming file and field, exit 1, the old report left in place.
        before = (out / "report.html").read_bytes()
        bad = fixture()
        bad["runs"][3]["times_ms"]["backend"]["median"] = "fast"
        missing_image = fixture()
        missing_image["runs"][1]["images"]["counts"] = "images/nothing_here.exr"
        cases = [(Path(tmp) / "absent.json", ["absent.json", "no such"]),
                 (write(tmp, "broken.json", "{\"runs\": ["), ["broken.json", "invalid JSON"]),
                 (write(tmp, "bad.json", bad), ["bad.json", "runs[3].times_ms.backend.median"]),
                 (write(DATA, ".missing-image.json", missing_image), ["runs[1].images.counts", "nothing_here.exr"])]
        try:
            for path, words in cases:
                r = report(FIXTURE, path, "--out", out)
                assert r.returncode != 0, f"{path.name}: exit 0"
                msg = r.stderr.strip()
                assert len(msg.splitlines()) == 1, f"{path.name}: not one message: {msg}"
                for w in words:
                    assert w in msg, f"{path.name}: {w!r} not in {msg!r}"
                assert (out / "report.html").read_bytes() == before, f"{path.name}: the old report was touched"
                r = report(path, "--out", Path(tmp) / "never")
                assert not (Path(tmp) / "never").exists(), f"{path.name}: a partial report was left"
            leftovers = [p.name for p in Path(tmp).iterdir() if p.name.startswith(".report-")]
            assert not leftovers, f"temporary folders left: {leftovers}"
        finally:
            (DATA / ".missing-image.json").unlink()
        # Never replaces a folder it did not make.
        other = Path(tmp) / "other"
        other.mkdir()
        (other / "keep.txt").write_text("x")
        assert report(FIXTURE, "--out", other).returncode != 0 and (other / "keep.txt").exists()


def find_chromium():
    for name in ("chromium", "chromium-browser", "google-chrome"):
        p = shutil.which(name)
        if p:
            return p
    return None


def browser_counts(chromium, page):
    with tempfile.TemporaryDirectory() as profile:
        r = subprocess.run([chromium, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                            "--disable-background-networking", "--disable-component-update", "--disable-sync",
                            "--disable-dev-shm-usage", f"--user-data-dir={profile}", "--virtual-time-budget=10000",
                            "--dump-dom", page.as_uri()], capture_output=True, text=True, timeout=120)
    m = re.search(r'<body[^>]*data-images="(\d+)"[^>]*data-images-ok="(\d+)"', r.stdout)
    assert m, f"the page's image check did not run (chromium exit {r.returncode}): {r.stderr[-500:]}"
    return int(m.group(1)), int(m.group(2)), r.stdout.count('data-loaded="0"')


def test_browser():
    chromium = find_chromium()
    if not chromium:
        print("test_report: SKIP browser: no chromium (apt-get install chromium, or scripts/setup)")
        return SKIP
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "rep"
        r = report(FIXTURE, "--out", out)
        assert r.returncode == 0, r.stderr
        total, ok, broken = browser_counts(chromium, out / "report.html")
        assert total == EXPECTED_IMAGES and ok == total and broken == 0, f"{total} images, {ok} loaded, {broken} broken"
        # The check itself sees a broken image.
        page = (out / "report.html").read_text()
        bad = Path(tmp) / "bad.html"
        bad.write_text(page.replace('src="data:image/png;base64,', 'src="data:image/png;base64,AAAA', 1))
        total, ok, broken = browser_counts(chromium, bad)
        assert ok == total - 1 and broken == 1, f"a broken image went unnoticed ({total}, {ok}, {broken})"


def test_perfcheck():
    with tempfile.TemporaryDirectory() as tmp:
        base = fixture()
        d0 = copy.deepcopy(base)
        base_path = write(tmp, "base.json", d0)
        r = perf_check(base_path, base_path)
        assert r.returncode == 0, r.stdout + r.stderr
        assert "time / reference" in r.stdout, r.stdout

        def variant(change):
            d = copy.deepcopy(d0)
            change(d)
            return perf_check(write(tmp, "new.json", d), base_path)

        def tiled(d):
            return next(x for x in d["runs"] if x["backend"] == "tiled" and x["images"])

        r = variant(lambda d: tiled(d)["vpls"].update(generated=tiled(d)["vpls"]["generated"] + 1))
        assert r.returncode == 1 and "vpls.generated" in r.stdout, r.stdout
        r = variant(lambda d: tiled(d)["stats"].update(vpls_per_pixel=tiled(d)["stats"]["vpls_per_pixel"] * 1.001))
        assert r.returncode == 1 and "stats.vpls_per_pixel" in r.stdout, r.stdout
        r = variant(lambda d: tiled(d)["error"]["indirect"].update(rmse=tiled(d)["error"]["indirect"]["rmse"] * 1.01))
        assert r.returncode == 1 and "error.indirect.rmse" in r.stdout, r.stdout
        r = variant(lambda d: tiled(d)["error"]["indirect"].update(rmse=tiled(d)["error"]["indirect"]["rmse"] * (1 + 1e-6)))
        assert r.returncode == 0, "a float-noise error change failed: " + r.stdout
        r = variant(lambda d: d["runs"].remove(tiled(d)))
        assert r.returncode == 1 and "missing" in r.stdout, r.stdout
        r = variant(lambda d: tiled(d)["times_ms"]["frame"].update(min=tiled(d)["times_ms"]["frame"]["min"] * 3))
        assert r.returncode == 1 and "time / reference" in r.stdout and "FAIL" in r.stdout, r.stdout
        # Within tolerance: tiled 50 % slower, and every backend (reference included) 40 % slower.
        r = variant(lambda d: tiled(d)["times_ms"]["frame"].update(min=tiled(d)["times_ms"]["frame"]["min"] * 1.5))
        assert r.returncode == 0, r.stdout

        def all_slower(d):
            for x in d["runs"]:
                if "times_ms" in x:
                    x["times_ms"]["frame"]["min"] *= 1.4
        assert variant(all_slower).returncode == 0
        # Timing-only parameters do not break the match; new runs are fine.
        r = variant(lambda d: d["runs"].append(dict(copy.deepcopy(tiled(d)), scene="new-scene")))
        assert r.returncode == 0 and "new" in r.stdout, r.stdout
        # Bad input: exit 2 and a message naming the file.
        r = perf_check(Path(tmp) / "absent.json", base_path)
        assert r.returncode == 2 and "absent.json" in r.stderr, r.stderr
        # --update copies NEW over BASELINE.
        target = Path(tmp) / "baseline" / "quick.json"
        r = perf_check(base_path, target, "--update")
        assert r.returncode == 0 and json.loads(target.read_text()) == d0, r.stdout + r.stderr


TESTS = {"schema": test_schema, "report": test_report, "browser": test_browser, "perfcheck": test_perfcheck}


def main(names):
    status = 0
    for name in names or TESTS:
        try:
            result = TESTS[name]()
        except AssertionError as e:
            print(f"test_report: FAIL {name}: {e}")
            status = 1
            continue
        if result == SKIP:
            status = status or SKIP
            continue
        print(f"test_report: ok {name}")
    return status


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
