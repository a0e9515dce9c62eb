#!/usr/bin/env python3
"""Tests of results/schema.json, scripts/analyze, scripts/report and scripts/perf-check on
tests/data/results/.
  test_report.py [schema|analysis|intervals|plans|ladder|analyze|findings|measured|report|browser|perfcheck|
                 backends|noexec ...]   (no argument: all)
Exit 0: passed; 1: failed; 77: skipped (browser: no chromium)."""
import copy
import html
import json
import math
import os
import re
import random
import shutil
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

import jsonschema

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "scripts"))
from slcreport import analysis, backends  # noqa: E402
DATA = ROOT / "tests" / "data" / "results"
FIXTURE = DATA / "fixture.json"
SCHEMA = json.loads((ROOT / "results" / "schema.json").read_text())
PY = sys.executable
SKIP = 77
# Figures the fixture calls for: equal error (glossy-ring at RSM 24 and 32: the configurations
# with curves), backends per error bound (glossy-ring at RSM 24 and 32; cornell-box's tiled with
# splatting beside it, at RSM 16 and 64 with both ranges and at RSM 32, has one error bound: a
# table, no plot), bounds, VPL count (cornell-box: tiled, splatting), seeds, per-frame (2 scenes),
# temporal; and one image grid: the exact reference + (indirect, error, counts) x 5 backends.
EXPECTED_FIGURES = 2 + 2 + 1 + 2 + 1 + 2 + 1
EXPECTED_IMAGES = EXPECTED_FIGURES + 1 + 3 * 5
SECTIONS = ["findings", "device", "equal-error", "bounds", "vplcount", "backends", "seeds", "times", "images",
            "frames", "temporal"]


def fixture():
    return json.loads(FIXTURE.read_text())


def write(folder, name, doc):
    p = Path(folder) / name
    p.write_text(doc if isinstance(doc, str) else json.dumps(doc))
    return p


def analyze(*args):
    return subprocess.run([PY, str(ROOT / "scripts" / "analyze"), *map(str, args)], capture_output=True, text=True)


def report(*args, env=None):
    return subprocess.run([PY, str(ROOT / "scripts" / "report"), *map(str, args)], capture_output=True, text=True,
                          env=None if env is None else {**os.environ, **env})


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
        for text in ["53.6", "17.5", "x tiled", "maxStorageBufferRange", "llvmpipe", "4b7aec661ecb", "Reinhard"]:
            assert text in page, f"{text!r} not in the page"
        assert "No runs " not in page, "a section of the fixture reported absent data"
        assert "Missing from these results" not in page, "the findings reported absent data"

        # "of ideal": speed-up over unculled / VPLs/px ratio, here (100 / 20) / (200 / 20) = 50 %; none for
        # unculled itself nor for a run without stats.
        d = fixture()
        tiled_run = next(r for r in d["runs"] if r["backend"] == "tiled" and r.get("stats"))
        runs = []
        for backend, ms, vpls in [("unculled", 100.0, 200.0), ("tiled", 20.0, 20.0), ("splatting", 30.0, None)]:
            r = dict(copy.deepcopy(tiled_run), backend=backend, images={})
            r["times_ms"]["backend"].update(median=ms, min=ms, max=ms, repeats=[ms] * 3, interval=[ms, ms])
            if vpls is None:
                r.pop("stats")
            else:
                r["stats"]["vpls_per_pixel"] = vpls
            runs.append(r)
        d["runs"] = runs
        assert report(write(tmp, "ideal.json", d), "--out", Path(tmp) / "ideal").returncode == 0
        # A second run replaces the report (this small one: the fixture's takes seconds).
        (Path(tmp) / "ideal" / "stale.png").write_bytes(b"")
        assert report(Path(tmp) / "ideal.json", "--out", Path(tmp) / "ideal").returncode == 0
        assert not (Path(tmp) / "ideal" / "stale.png").exists(), "the second run kept the first one's files"
        rows = {line.split("|")[3].strip(): line.split("|")[7].strip()
                for line in (Path(tmp) / "ideal" / "report.md").read_text().splitlines()
                if line.startswith("| ") and line.count("|") == 15}
        assert rows.get("tiled") == "50 %" and rows.get("unculled") == "-" and rows.get("splatting") == "-", rows

        # Degrades: one run of one frame, no images, stats, errors or times in most sections. The
        # sections without data are left out and named in one line at the end; one frame draws no plot.
        d = fixture()
        run = d["runs"][0]
        for k in ("stats", "error", "temporal"):
            run.pop(k, None)
        run["images"] = {}
        run["frame_times_ms"] = run["frame_times_ms"][:1]
        d["runs"] = [run]
        r = report(write(tmp, "thin.json", d), "--out", Path(tmp) / "thin")
        assert r.returncode == 0, r.stderr
        thin = (Path(tmp) / "thin" / "report.html").read_text()
        assert "No runs " not in thin, "a section without data was written"
        shown = re.findall(r'<h2 id="([^"]+)"', thin)
        assert shown == ["findings", "device", "times"], shown
        omitted = re.findall(r"Not in this file: ([^<]*)</p>", thin)
        assert len(omitted) == 1 and thin.rstrip().endswith(f"Not in this file: {omitted[0]}</p>\n</body></html>"), \
            "no closing line of the sections left out"
        for title in ("Time at equal error", "(a) Sphere", "(b) Time", "(c) Culling", "(d) Error", "Images",
                      "Per-frame times", "Temporal stability"):
            assert title in html.unescape(omitted[0]), f"{title} not listed as left out: {omitted[0]}"
        assert "<img " not in thin, "a plot of one frame"
        for what in ["backends at one error bound", "sphere against spheroid", "VPL count", "seeds"]:
            assert re.search(f"Missing from these results:[^<]*{what}", thin), f"the findings miss no {what}"
        d["runs"] = []
        r = report(write(tmp, "empty.json", d), "--out", Path(tmp) / "empty")
        assert r.returncode == 0, r.stderr

        # Bad input: one message naming file and field, exit 2, the old report left in place.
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
                assert r.returncode == 2, f"{path.name}: exit {r.returncode}, not 2"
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
        assert report(FIXTURE, "--out", other).returncode == 2 and (other / "keep.txt").exists()


def pt(error, time_ms, delta=None, interval=None):
    return {"error": error, "time_ms": time_ms, "error_bound": delta if delta is not None else error,
            "time_interval": interval}


def close(a, b, rel=1e-9):
    return a is not None and b is not None and abs(a - b) <= rel * max(abs(a), abs(b))


def test_analysis():
    # The time at a target error is the fastest measured point at or below it: never interpolated.
    curve = [pt(e, 0.64 / e) for e in (0.064, 0.016, 0.004)]
    stair = analysis.staircase(curve)
    assert [p["error"] for p in stair] == [0.004, 0.016, 0.064], stair
    for target, want in ((0.004, 160), (0.005, 160), (0.01, 160), (0.016, 40), (0.03, 40), (0.064, 10), (0.5, 10)):
        p, why = analysis.at_error(stair, target)
        assert p["time_ms"] == want and why is None, (target, p, why)
    # Unreachable below the lowest error measured: no point and a reason, never extrapolated.
    p, why = analysis.at_error(stair, 0.001)
    assert p is None and why.startswith("unreachable") and "0.004" in why, why
    # A non-monotone measurement: delta 2e-3's run was slower than delta 5e-4's (noise). The point
    # both more accurate and faster wins; the other is dominated and dropped.
    noisy = [pt(0.05, 10, 8e-3), pt(0.02, 50, 2e-3), pt(0.01, 40, 5e-4), pt(0.004, 160, 1.25e-4)]
    stair = analysis.staircase(noisy)
    assert [p["error"] for p in stair] == [0.004, 0.01, 0.05], stair
    assert analysis.at_error(stair, 0.02)[0]["time_ms"] == 40
    # The regression case of the lower convex hull, which dropped the measured (0.0316, 30 ms) for
    # being above the chord of its neighbours and reported 10 ms at RMSE 0.0316: the measured 30 ms
    # is what the staircase reports.
    stair = analysis.staircase([pt(0.1, 1), pt(0.01, 100), pt(0.0316, 30)])
    assert [p["error"] for p in stair] == [0.01, 0.0316, 0.1], stair
    assert analysis.at_error(stair, 0.0316)[0]["time_ms"] == 30
    assert analysis.at_error(stair, 0.05)[0]["time_ms"] == 30
    # Targets: round values that the most staircases reach.
    targets = analysis.choose_targets([[pt(0.004, 1), pt(0.064, 1)], [pt(0.001, 1), pt(0.016, 1)]])
    assert targets[:2] == [0.001, 0.002] and 0.005 in targets and 0.01 in targets, targets
    assert all(b / a >= 1.9 for a, b in zip(targets, targets[1:])), targets
    # Ratios carry an interval and rank only where it parts from 1.
    c = analysis.comparison(pt(0.01, 10, interval=[9, 11]), pt(0.01, 30, interval=[28, 33]))
    assert c["speedup"] == 3 and close(c["interval"][0], 28 / 11) and close(c["interval"][1], 33 / 9), c
    assert c["verdict"] == "faster", c
    c = analysis.comparison(pt(0.01, 10, interval=[9, 12]), pt(0.01, 11, interval=[10, 13]))
    assert c["verdict"] == "indistinguishable", c
    assert analysis.comparison(pt(0.01, 10), pt(0.01, 30))["verdict"] is None, "ranked without an interval"
    # From whole results: backends that share an image compare per error bound, others at equal error.
    ee = next(e for e in analysis.analyze(fixture())["equal_error"] if e["problem"]["rsm"] == 24)
    assert ee["targets"][0] == 0.001, ee["targets"]
    d = next(d for d in ee["per_delta"] if d["method"] == "tiled ellipsoid stochastic N8"
             and d["over"] == "clustered ellipsoid stochastic N8" and d["error_bound"] == 2.5e-4)
    assert close(d["speedup"], 3360 / 160) and close(d["interval"][0], 3360 * 0.93 / (160 * 1.06)), d
    assert not any(d["differs_in"] in ("range", "interleave") for d in ee["per_delta"]), "different images per delta"
    s = analysis.speedup(ee, 0.005, "tiled ellipsoid stochastic N8", "tiled ellipsoid stochastic N1")
    assert close(s["speedup"], 400 / 160), s  # N1's fastest point at RMSE <= 0.005: 0.004 in 400 ms
    assert analysis.speedup(ee, 0.001, "tiled ellipsoid stochastic N8", "tiled ellipsoid stochastic N1")["speedup"] \
        is None
    tiled8 = next(m for m in ee["methods"] if m["label"] == "tiled ellipsoid stochastic N8")
    miss = next(x for x in tiled8["at_targets"] if x["target"] == 0.001)
    assert miss["time_ms"] is None and miss["reason"].startswith("unreachable"), miss
    # A tiled variant (an option off its default) is a method of its own, compared with the paper's
    # tiled per error bound (same image), not merged into its points; a record without the key (an
    # older build's) is the default.
    d = fixture()
    variant = [copy.deepcopy(r) for r in d["runs"] if r["status"] == "ok" and r["backend"] == "tiled"
               and r["scene"] == "glossy-ring" and r["parameters"]["rsm"] == 24]
    assert variant and not any("tile_test" in r["parameters"] for r in variant), "the fixture predates tile_test"
    for r in variant:
        r["parameters"]["tile_test"] = "all"
        for k in ("median", "min", "max"):
            r["times_ms"]["backend"][k] *= 0.8
        r["times_ms"]["backend"]["repeats"] = [x * 0.8 for x in r["times_ms"]["backend"].get("repeats", [])]
    d["runs"] += variant
    ee = next(e for e in analysis.analyze(d)["equal_error"] if e["problem"]["rsm"] == 24)
    label = "tiled ellipsoid stochastic N8 tile_test=all"
    m = next(m for m in ee["methods"] if m["label"] == label)
    assert m["method"]["options"] == {"tile_test": "all"}, m["method"]
    paper = next(m for m in ee["methods"] if m["label"] == "tiled ellipsoid stochastic N8")
    assert paper["method"]["options"] == {} and len(paper["points"]) == len(m["points"]), paper["method"]
    d_opt = [x for x in ee["per_delta"] if x["differs_in"] == "options"]
    assert d_opt and all(x["over"] == x["method"] + " tile_test=all" for x in d_opt), d_opt
    x = next(x for x in d_opt if x["error_bound"] == 2.5e-4 and x["method"] == paper["label"])
    assert close(x["speedup"] if x["method"] == label else 1 / x["speedup"], 1 / 0.8), x
    # Bias from K >= 8 seeds with a t-interval; fewer seeds: none.
    run = {"error": {"seed_bias": [0.01, -0.01] * 4}}
    b = analysis.seed_bias(run)
    assert b["k"] == 8 and b["mean"] == 0 and b["holds_zero"] and not b["one_image"], b
    assert close(b["interval"][1], 2.365 * statistics.stdev(run["error"]["seed_bias"]) / math.sqrt(8)), b
    assert analysis.seed_bias({"error": {"seed_bias": [0.01] * 4}}) is None
    b = analysis.seed_bias({"error": {"seed_bias": [-0.2] * 8}})
    assert b["one_image"] and not b["holds_zero"] and b["interval"] == [-0.2, -0.2], b


def test_intervals():
    """The ratio interval of two methods' repeats covers the true ratio in >= 90 % of 1000 draws of
    synthetic noisy times (R repeats each as the default plan times them, 10-20 % noise, a slow
    drift shared by both). With min-max intervals it misses when all R repeats of one method fall
    above all of the other's: 2 / C(2R, R), 10 % for R = 3, 2.9 % for R = 4."""
    repeats = json.loads((ROOT / "scripts" / "plans" / "default.json").read_text())["repeats"]
    rng = random.Random(24)
    covered, draws = 0, 1000
    for _ in range(draws):
        true_a, ratio = rng.uniform(1, 100), rng.choice([0.5, 1.0, 1.3, 2.4, 8.0])
        noise = rng.uniform(0.10, 0.20)
        a, b = [], []
        for r in range(repeats):  # alternated: round r times a, then b
            drift = 1 + 0.05 * r
            a.append(true_a * drift * math.exp(rng.gauss(0, noise)))
            b.append(true_a * ratio * drift * math.exp(rng.gauss(0, noise)))
        c = analysis.comparison({"time_ms": statistics.median_low(a), "time_interval": [min(a), max(a)]},
                               {"time_ms": statistics.median_low(b), "time_interval": [min(b), max(b)]})
        covered += c["interval"][0] <= ratio <= c["interval"][1]
    assert covered >= 0.9 * draws, f"the interval covered the true ratio in {covered} of {draws} draws"
    print(f"test_report: intervals: the ratio interval covered the true ratio in {covered} of {draws} draws")


def test_plans():
    """Every part of every shipped plan times warm frames only: a median of >= 3 timed frames after
    >= 1 warm-up, repeated >= 3 times in the default and paper plans (the exact reference and the
    bias seeds are not timed)."""
    defaults = {"frames": 5, "warmup": 1, "repeats": 1}  # harness/bench/parameters.cpp
    plans = sorted((ROOT / "scripts" / "plans").glob("*.json"))
    assert len(plans) >= 4, plans
    for path in plans:
        plan = json.loads(path.read_text())
        for k, part in enumerate(plan.get("parts", [{}])):
            merged = {**defaults, **{f: v for f, v in plan.items() if f != "parts"}, **part}
            where = f"{path.name}: parts[{k}]"
            assert merged["frames"] >= 3, f"{where}: {merged['frames']} timed frames"
            assert merged["warmup"] >= 1, f"{where}: a cold frame (warmup {merged['warmup']})"
            if path.stem in ("default", "paper"):
                assert merged["repeats"] >= 3, f"{where}: {merged['repeats']} repeats: no interval"


def size_plan(*args):
    return subprocess.run([PY, str(ROOT / "scripts" / "size-plan"), *map(str, args)], capture_output=True, text=True)


def test_ladder():
    """./scripts/bench sizes the default plan to the device: today's 160x96 with RSM 64 at lavapipe's
    throughput (the cost model's 4e7 pixel-VPL pairs/s), the paper's 1920x1080 with RSM 256 at 1000x
    it; --size overrides; the sized plan still expands (slcbench checks it) and fits the budget."""
    plan = ROOT / "scripts" / "plans" / "default.json"
    with tempfile.TemporaryDirectory() as tmp:
        out, sizing = Path(tmp) / "plan.json", Path(tmp) / "sizing.json"
        for pairs, res, rsm in ((4e7, "160x96", 64), (4e10, "1920x1080", 256)):
            r = size_plan(plan, "--out", out, "--sizing", sizing, "--throughput", pairs)
            assert r.returncode == 0, r.stderr
            z = json.loads(sizing.read_text())
            assert (z["resolution"], z["rsm"]) == (res, rsm) and z["estimate_s"] <= 300, (pairs, z)
            assert z["sentence"].startswith(f"Size {res} with RSM {rsm}") and "fits 300 s" in z["sentence"], z
            sized = json.loads(out.read_text())
            assert sized["resolutions"] == [res] and sized["rsm"] == [rsm], sized
        r = size_plan(plan, "--out", out, "--sizing", sizing, "--size", "640x360/128")
        assert r.returncode == 0 and json.loads(sizing.read_text())["resolution"] == "640x360", r.stderr
        assert "--size" in json.loads(sizing.read_text())["sentence"]
        r = size_plan(plan, "--out", out, "--sizing", sizing, "--size", "999x1/3")
        assert r.returncode == 2 and "--size: 999x1/3" in r.stderr, r.stderr
        # The report's first line says which size and why.
        path = write(DATA, ".sized.json", fixture())
        try:
            assert analyze(path, "--sizing", sizing).returncode == 0
            text, _ = first_screen(path)
        finally:
            path.unlink(missing_ok=True)
        assert text[0] == json.loads(sizing.read_text())["sentence"], text[0]


def test_analyze():
    with tempfile.TemporaryDirectory() as tmp:
        path = write(tmp, "r.json", fixture())
        r = analyze(path)
        assert r.returncode == 0, r.stderr
        doc = json.loads(path.read_text())
        errors = list(jsonschema.Draft202012Validator(SCHEMA).iter_errors(doc))
        assert not errors, f"analysis invalid: {errors[0].message} at {list(errors[0].absolute_path)}"
        assert doc["runs"] == fixture()["runs"], "analyze changed the runs"
        assert doc["analysis"]["device"].startswith("llvmpipe"), doc["analysis"]["device"]
        first = path.read_text()
        assert analyze(path).returncode == 0 and path.read_text() == first, "a second analysis is not a replacement"
        r = analyze(path, "--targets", "0.01,0.002")
        assert r.returncode == 0, r.stderr
        ee = next(e for e in json.loads(path.read_text())["analysis"]["equal_error"] if e["problem"]["rsm"] == 24)
        assert ee["targets"] == [0.002, 0.01], ee["targets"]
        assert [p.name for p in Path(tmp).iterdir()] == ["r.json"], "a temporary file was left"
        # Bad input: one message naming the file, exit 2, the file untouched.
        before = path.read_bytes()
        r = analyze(path, "--targets", "fast")
        assert r.returncode == 2 and "--targets" in r.stderr and path.read_bytes() == before, r.stderr
        bad = fixture()
        bad["runs"][3]["times_ms"]["backend"]["median"] = "fast"
        bad_path = write(tmp, "bad.json", bad)
        before = bad_path.read_bytes()
        r = analyze(bad_path)
        assert r.returncode == 2 and "bad.json" in r.stderr and "runs[3].times_ms.backend.median" in r.stderr, r.stderr
        assert bad_path.read_bytes() == before, "a bad file was rewritten"
        r = analyze(Path(tmp) / "absent.json")
        assert r.returncode == 2 and "absent.json" in r.stderr, r.stderr


def sentences(page):
    """The findings' paragraphs of a report page."""
    body = page.split('id="findings"', 1)[1].split("<h2", 1)[0]
    return [html.unescape(p) for p in re.findall(r"<p>(.*?)</p>", body, re.S)]


def fig(v, digits=3):
    """How the findings print a measured figure."""
    return f"{v:.0f}" if abs(v) >= 10 ** digits else f"{v:.{digits}g}"


_screens = {}


def first_screen(path):
    """The findings' sentences and the page of the report of PATH, made once a process for a file's
    content (the fixture's takes seconds, and findings and measured both read it)."""
    key = (str(path), Path(path).read_bytes())
    if key not in _screens:
        with tempfile.TemporaryDirectory() as tmp:
            r = report(path, "--out", Path(tmp) / "rep")
            assert r.returncode == 0, r.stderr
            page = (Path(tmp) / "rep" / "report.html").read_text()
        _screens[key] = sentences(page), page
    return _screens[key]


def test_findings():
    """Every number of the first screen, recomputed here from the fixture's runs."""
    runs = fixture()["runs"]
    stored = DATA / ".analyzed.json"
    try:
        stored.write_text(json.dumps(fixture()))
        assert analyze(stored).returncode == 0
        (computed, page0), (text, page1) = first_screen(FIXTURE), first_screen(stored)
    finally:
        stored.unlink(missing_ok=True)
    assert "no analysis section in the file" in page0 and "no analysis section" not in page1
    assert computed == text, "the stored analysis and the computed one disagree"
    assert text[0].startswith("Measured on llvmpipe (LLVM 15.0.6, 256 bits)") and "4b7aec661ecb" in text[0], text[0]
    assert "No figure here is interpolated" in text[0] and "min-max over the repeats" in text[0], text[0]

    def sel(**kw):
        return [r for r in runs if r.get("status") == "ok" and all(
            (r.get(k) if k in ("scene", "backend") else r["parameters"].get(k)) == v for k, v in kw.items())]

    def reps(r):
        return r["times_ms"]["backend"]["repeats"]

    def timed(r):  # how the first screen prints a run's time
        return f"{fig(statistics.median_low(reps(r)))} ms [{fig(min(reps(r)))}-{fig(max(reps(r)))}]"

    # Backends at one error bound (they render the same image): glossy-ring at RSM 24, the smallest
    # delta where tiled is measured beside the most backends.
    eq = next(s for s in text if s.startswith("Backends, glossy-ring (16x12, RSM 24) on llvmpipe, "))
    one = {b: sel(scene="glossy-ring", rsm=24, backend=b, interleave=8, range="stochastic", error_bound=2.5e-4)[0]
           for b in ("tiled", "splatting", "clustered", "unculled")}
    assert "at delta 0.00025 (RMSE 0.004;" in eq, eq
    assert f"tiled (tiled ellipsoid stochastic N8) {timed(one['tiled'])};" in eq, eq
    for b, name in (("splatting", "splatting"), ("clustered", "clustered"), ("unculled", "the unculled estimate")):
        t, o = one["tiled"], one[b]
        lo, hi = min(reps(o)) / max(reps(t)), max(reps(o)) / min(reps(t))
        ratio = statistics.median_low(reps(o)) / statistics.median_low(reps(t))
        want = f"{name} {timed(o)}, {ratio:.2g}x [{lo:.2g}-{hi:.2g}x] tiled's: tiled faster"
        assert want in eq, (want, eq)
    assert "clustered / tiled differs from the paper's by more than 2x: cause not known" in eq, eq
    assert "Paper (glossy VPLs only, GTX 970, 1920x1080, 65536 VPLs): tiled 1.6-2.2x less than clustered" in eq, eq
    # Interleave 8's floor, and what interleave 1 reaches below it: measured runs.
    floor = next(s for s in text if s.startswith("Interleave 8"))
    n8 = min(sel(scene="glossy-ring", rsm=24, backend="tiled", interleave=8, range="stochastic"),
             key=lambda r: r["error"]["indirect"]["rmse"])
    n1 = min(sel(scene="glossy-ring", rsm=24, backend="tiled", interleave=1, range="stochastic"),
             key=lambda r: r["error"]["indirect"]["rmse"])
    assert f"below RMSE {fig(n8['error']['indirect']['rmse'])} on glossy-ring" in floor, floor
    assert f"reaches RMSE {fig(n1['error']['indirect']['rmse'])} in {timed(n1)}" in floor, floor
    # (a) glossy counts (stats.glossy), not the sums over lobes; times with their intervals.
    bounds = next(s for s in text if s.startswith("Bounds, glossy-ring"))
    alphas = [0.4, 0.2, 0.1, 0.05]
    a_runs = {(a, b): next(r for r in runs if r["parameters"].get("alpha") == a and r["parameters"]["bounds"] == b)
              for a in alphas for b in ("sphere", "spheroid")}
    sphere = " / ".join(fig(a_runs[(a, "sphere")]["stats"]["glossy"]["vpls_per_pixel"]) for a in alphas)
    spheroid = " / ".join(fig(a_runs[(a, "spheroid")]["stats"]["glossy"]["vpls_per_pixel"]) for a in alphas)
    assert f"spheres {sphere} against spheroids (the paper's ellipsoids) {spheroid}" in bounds, (sphere, spheroid, bounds)
    # The narrowed ellipsoid, measured at alpha 0.1 only: its count and its ratio to the spheroid's.
    narrowed = next(r for r in runs if r["parameters"].get("alpha") == 0.1 and r["parameters"]["bounds"] == "ellipsoid")
    n_vpp, p_vpp = narrowed["stats"]["glossy"]["vpls_per_pixel"], a_runs[(0.1, "spheroid")]["stats"]["glossy"]["vpls_per_pixel"]
    assert (f"narrowed out of the plane of incidence (--bounds ellipsoid, the default), at alpha 0.1: {fig(n_vpp)} "
            f"VPLs/pixel ({p_vpp / n_vpp:.2g}x fewer than the spheroid)") in bounds, bounds
    assert "paper (GTX 970, 1920x1080, 65536 VPLs): 53.6 / 111.3 / 153.1 / 156.3 against 17.5 / 17.5 / 14.7 / 11.4 " \
           "VPLs/pixel" in bounds, bounds
    assert "11.3 / 18.2 / 22.3 / 23.3 against 7.2 / 7.2 / 6.6 / 6.3 ms" in bounds, bounds
    # Equal times of the volumes in the fixture: their intervals overlap, no ranking.
    assert bounds.count("indistinguishable on this device") == 5 and " faster" not in bounds, bounds
    # (b) VPL count at the one delta: time, counts and the K-seed bias at the smallest and largest RSM.
    vc = next(s for s in text if s.startswith("VPL count, cornell-box (16x12), tiled"))
    for kind in ("stochastic", "fixed"):
        lo, hi = (sel(scene="cornell-box", backend="tiled", range=kind, rsm=n)[0] for n in (16, 64))
        want = (f"{kind} ranges test {fig(lo['stats']['vpls_per_pixel'])} -> {fig(hi['stats']['vpls_per_pixel'])} "
                f"VPLs/pixel")
        assert want in vc, (want, vc)
        assert f"in {timed(lo)} -> {timed(hi)}" in vc, vc
        for r in (lo, hi):
            b = r["error"]["seed_bias"]
            mean = statistics.fmean(b)
            if kind == "fixed":
                want = f"bias {100 * mean:+.1f} % (every one of 8 seeds renders the same image: exact, no seed noise)"
            else:
                half = 2.365 * statistics.stdev(b) / math.sqrt(8)
                want = (f"bias {100 * mean:+.1f} % [{100 * (mean - half):+.1f}, {100 * (mean + half):+.1f} %] over 8 "
                        f"seeds (holds 0: unbiased within it)")
            assert want in vc, (want, vc)
        assert f"from {lo['vpls']['generated']} to {hi['vpls']['generated']} VPLs" in vc, vc
    # (d) seeds: a slope with its interval with stochastic ranges; with the fixed range, 0 by construction.
    s = next(s for s in text if s.startswith("Seeds,") and "tiled ellipsoid stochastic N1" in s)
    seeds = sel(scene="glossy-ring", rsm=20, range="stochastic")[0]["error"]["seeds"]
    assert f"goes from {fig(seeds[0]['rmse'])} at K = 1 to {fig(seeds[-1]['rmse'])} at K = 8" in s, s
    assert "log-log slope -0.5 [-0.5, -0.5]" in s and "over 8 seeds (holds 0" in s, s
    s = next(s for s in text if s.startswith("Seeds,") and "tiled ellipsoid fixed N1" in s)
    assert "slope is 0 by construction, not a measurement" in s and "log-log slope" not in s, s
    # What to use: per target, the fastest measured configuration meeting it.
    body = html.unescape(page1.split('id="findings"', 1)[1].split("<h2", 1)[0])
    rows = re.findall(r"<tr><td[^>]*>glossy-ring \(16x12, RSM 24\)</td><td[^>]*>([^<]*)</td><td[^>]*>([^<]*)</td>"
                      r"<td[^>]*>([^<]*)</td><td[^>]*>([^<]*)</td></tr>", body)
    assert rows, body[-2000:]
    rsm24 = sel(scene="glossy-ring", rsm=24)
    for target, config, t, e in rows:
        meets = [r for r in rsm24 if r["error"]["indirect"]["rmse"] <= float(target)]
        best = min(meets, key=lambda r: statistics.median_low(reps(r)))
        p = best["parameters"]
        want = f"{best['backend']}, {p['bounds']} bounds, {p['range']} range, interleave {p['interleave']}, " \
               f"delta {fig(p['error_bound'])}, tile {p['tile']}"
        assert config == want and t == timed(best).replace(" ms", "") and e == fig(best["error"]["indirect"]["rmse"]), \
            (target, config, want, t, e)


MEASURED_TIME = re.compile(r"(?<![\w.~\[-])(\d[\d.]*) ms( \[(\d[\d.]*)-(\d[\d.]*)\])?")


def test_measured():
    """Every unmarked time on the report's first screen and in its equal-error tables is a time that a
    run measured: a repeat's median (or a run's median), as printed."""
    doc = fixture()
    measured = set()
    for r in doc["runs"]:
        t = r.get("times_ms", {}).get("backend", {})
        measured.update(fig(v) for v in t.get("repeats", []) + [t.get("median")] if v is not None)
    text, page = first_screen(FIXTURE)
    found = 0
    for s in text:
        for m in MEASURED_TIME.finditer(s.split("Paper (")[0].split("; paper (")[0]):
            for v in (m.group(1), m.group(3), m.group(4)):
                if v is not None:
                    found += 1
                    assert v in measured, f"{v} ms is no run's measured time: {s}"
    # Table cells of times: "12.3 [11.9-13.0]" in the findings and equal-error sections.
    for sec in ("findings", "equal-error", "backends"):
        body = page.split(f'id="{sec}"', 1)[1].split("<h2", 1)[0]
        for m in re.finditer(r"<td[^>]*>(~?)(\d[\d.]*) \[(\d[\d.]*)-(\d[\d.]*)\]</td>", body):
            if m.group(1) == "~":  # marked interpolated
                continue
            for v in m.group(2, 3, 4):
                found += 1
                assert v in measured, f"{sec}: {v} ms in a table is no run's measured time"
    assert found > 50, f"only {found} times checked"
    # And the check itself sees a time that no run measured.
    planted = copy.deepcopy(doc)
    run = next(r for r in planted["runs"] if r["backend"] == "tiled" and r["parameters"].get("rsm") == 24)
    run["times_ms"]["backend"]["repeats"][0] *= 1.5
    try:
        text, _ = first_screen(write(DATA, ".planted.json", planted))
    finally:
        (DATA / ".planted.json").unlink(missing_ok=True)
    assert any(v not in measured for s in text for m in MEASURED_TIME.finditer(s) for v in m.group(1, 3, 4) if v), \
        "a changed time went unseen"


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
        # A parameter a later version records (in every new run, in no baseline run) leaves the match
        # as it was; a changed value of a parameter both record is another configuration.
        def added_parameter(d):
            for x in d["runs"]:
                if "parameters" in x:
                    x["parameters"]["added_later"] = 7
        r = variant(added_parameter)
        assert r.returncode == 0 and "missing" not in r.stdout, r.stdout
        r = variant(lambda d: tiled(d)["parameters"].update(rsm=tiled(d)["parameters"]["rsm"] + 1))
        assert r.returncode == 1 and "missing" in r.stdout, r.stdout
        # A baseline written before a parameter was recorded (the schema requires it now) is read without
        # it, with a note, and matched on the rest; any other field it lacks is still bad input.
        def before_list_bits(d):
            for x in d["runs"]:
                x.get("parameters", {}).pop("list_bits", None)
        older = copy.deepcopy(d0)
        before_list_bits(older)
        older_path = write(tmp, "older.json", older)
        r = perf_check(base_path, older_path)
        assert r.returncode == 0 and "predate the parameter(s) list_bits" in r.stdout, r.stdout + r.stderr
        r = perf_check(base_path, older_path, "--ratio-factor", "1.0", "--ratio-slack", "0")
        assert r.returncode == 0 and "missing" not in r.stdout, r.stdout
        r = perf_check(older_path, base_path)
        assert r.returncode == 2 and "list_bits" in r.stderr, "a new file lacking a parameter passed: " + r.stderr
        # A baseline that predates a stats count (the floor) is read without it, and the count is not compared;
        # the new file's floor is still checked where the baseline has one.
        def before_floor(d):
            for x in d["runs"]:
                for st in [x.get("stats") or {}] + [f.get("stats") or {} for f in x.get("frames", [])]:
                    for lobe in (st, st.get("diffuse") or {}, st.get("glossy") or {}):
                        lobe.pop("floor_vpls_per_pixel", None)
        no_floor = copy.deepcopy(d0)
        before_floor(no_floor)
        r = perf_check(base_path, write(tmp, "no_floor.json", no_floor))
        assert r.returncode == 0 and "predate stats.floor_vpls_per_pixel" in r.stdout, r.stdout + r.stderr
        r = variant(lambda d: tiled(d)["stats"].update(floor_vpls_per_pixel=tiled(d)["stats"]["floor_vpls_per_pixel"] + 1))
        assert r.returncode == 1 and "stats.floor_vpls_per_pixel" in r.stdout and "FAIL" in r.stdout, r.stdout
        older["runs"][0].pop("vpls" if "vpls" in older["runs"][0] else "scene")
        r = perf_check(base_path, write(tmp, "older.json", older))
        assert r.returncode == 2 and "older.json" in r.stderr, r.stderr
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


def test_backends():
    """A backend that no script names ("froxel", runs copied from splatting's) flows through the analysis
    and the report as a culling backend, with the binary's list and with slcreport/backends.json
    where no binary is (SLCBENCH empty)."""
    d = fixture()  # glossy-ring at RSM 24 without images: a report of seconds
    d["runs"] = [dict(r, images={}) for r in d["runs"] if r["status"] == "ok" and r["scene"] == "glossy-ring"
                 and r["parameters"]["rsm"] == 24]
    d["runs"] += [dict(copy.deepcopy(r), backend="froxel") for r in d["runs"] if r["backend"] == "splatting"]
    path = write(DATA, ".froxel.json", d)
    try:
        for env in ({}, {"SLCBENCH": ""}):
            os.environ.update(env)
            try:
                bk = backends.load([d])
                ee = next(e for e in analysis.analyze(d, bk=bk)["equal_error"] if e["problem"]["rsm"] == 24)
            finally:
                os.environ.pop("SLCBENCH", None)
            assert bk.source.endswith("backends.json") == bool(env), bk.source
            assert bk.culls("froxel") and bk.order("froxel") < bk.order("unculled"), bk.entries
            labels = [m["label"] for m in ee["methods"]]
            assert "froxel ellipsoid stochastic N8" in labels, labels  # bounds kept: it culls
            assert any(p["method"] == "tiled ellipsoid stochastic N8" and p["over"] == "froxel ellipsoid stochastic N8"
                       for p in ee["per_delta"]), "froxel is not compared with tiled per error bound"
            with tempfile.TemporaryDirectory() as tmp:
                r = report(path, "--out", Path(tmp) / "rep", env=env)
                assert r.returncode == 0, r.stderr
                md = (Path(tmp) / "rep" / "report.md").read_text()
            head = next(s for s in md.splitlines() if s.startswith("Backends, glossy-ring (16x12, RSM 24)"))
            assert "; froxel 384 ms [357-407], 2.4x [2.1-2.7x] tiled's: tiled faster;" in head, head
            assert "| froxel ms | froxel / tiled |" in md, "no froxel column in (c)"
            configs = {}  # the times table's backends per configuration, in its order
            for line in md.split("## Backend times per scene", 1)[1].split("\n\n")[2].splitlines()[2:]:
                cells = [c.strip() for c in line.split("|")]
                configs.setdefault((cells[1], cells[2]), []).append(cells[3])
            order = ["tiled", "splatting", "clustered", "froxel", "unculled", "reference"]
            with_froxel = [b for b in configs.values() if "froxel" in b]
            assert with_froxel and all(b == [x for x in order if x in b] for b in with_froxel), with_froxel
    finally:
        path.unlink(missing_ok=True)


def test_variants():
    """A tiled variant (tile_test off its default) is a method of its own in the equal-error tables and a
    row beside the paper's tiled in the times table's configuration, named by its option."""
    d = fixture()
    d["runs"] = [dict(r, images={}) for r in d["runs"] if r["status"] == "ok" and r["scene"] == "glossy-ring"
                 and r["parameters"]["rsm"] == 24]
    d["runs"] += [copy.deepcopy(r) for r in d["runs"] if r["backend"] == "tiled"]
    for r in d["runs"][-len([r for r in d["runs"] if r["backend"] == "tiled"]) // 2:]:
        r["parameters"]["tile_test"] = "all"
    path = write(DATA, ".variants.json", d)
    try:
        with tempfile.TemporaryDirectory() as tmp:
            r = report(path, "--out", Path(tmp) / "rep")
            assert r.returncode == 0, r.stderr
            md = (Path(tmp) / "rep" / "report.md").read_text()
        assert "| tiled ellipsoid stochastic N8 tile_test=all |" in md, "no equal-error row for the variant"
        times = md.split("## Backend times per scene", 1)[1].split("\n\n")[2].splitlines()[2:]
        rows = {}
        for line in times:
            cells = [c.strip() for c in line.split("|")]
            rows.setdefault(cells[2], []).append(cells[3])
        for cfg, names in rows.items():
            if "tiled" in names:
                assert "tiled tile_test=all" in names and names.index("tiled tile_test=all") == names.index("tiled") + 1, \
                    (cfg, names)
    finally:
        path.unlink(missing_ok=True)


def test_noexec():
    """Importing the analysis (and results, backends) runs nothing: under a Python other than the venv's
    the importing process goes on, where the old module replaced it by the venv's (os.execv)."""
    python = Path(sys.base_prefix) / "bin" / "python3"  # never a venv's
    assert python.exists(), f"{python}: no Python outside the venv"
    with tempfile.TemporaryDirectory() as tmp:
        probe = write(tmp, "probe.py", f"""import os, sys
print("before", os.getpid(), flush=True)
sys.path.insert(0, {str(ROOT / "scripts")!r})
from slcreport import analysis, backends, results, venv
print("after", os.getpid(), sys.prefix, flush=True)
""")
        r = subprocess.run([str(python), str(probe)], capture_output=True, text=True,
                           env={k: v for k, v in os.environ.items() if k != "SLC_REPORT_NO_REEXEC"})
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert len(lines) == 2 and lines[0].startswith("before ") and lines[1].startswith("after "), r.stdout
    assert lines[0].split()[1] == lines[1].split()[1], r.stdout
    assert Path(lines[1].split()[2]).resolve() != (ROOT / ".venv").resolve(), f"re-executed under the venv: {r.stdout}"


TESTS = {"schema": test_schema, "analysis": test_analysis, "intervals": test_intervals, "plans": test_plans, "ladder": test_ladder, "analyze": test_analyze, "findings": test_findings, "measured": test_measured,
         "report": test_report, "browser": test_browser, "perfcheck": test_perfcheck, "backends": test_backends,
         "variants": test_variants, "noexec": test_noexec}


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
