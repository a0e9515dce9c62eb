"""Reading slcbench results files, and the equal-error analysis that scripts/analyze writes into
them (results/README.md, "Analysis"). Shared by scripts/report, scripts/perf-check and
scripts/analyze; importing it re-executes the calling script under the project's venv."""
import json
import math
import os
import statistics
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
VENV = ROOT / ".venv"
SCHEMA = ROOT / "results" / "schema.json"


def use_venv():
    """The venv has numpy, matplotlib, OpenEXR and jsonschema: run the calling script under it
    whatever started it (once: the environment variable stops a loop)."""
    python = VENV / "bin" / "python"
    if Path(sys.prefix).resolve() != VENV.resolve() and python.exists() and not os.environ.get("SLC_REPORT_NO_REEXEC"):
        os.environ["SLC_REPORT_NO_REEXEC"] = "1"
        os.execv(str(python), [str(python), str(Path(sys.argv[0]).resolve()), *sys.argv[1:]])


use_venv()


class ResultsError(Exception):
    """Bad input: the message names the file and the field."""


def field_path(parts):
    out = ""
    for p in parts:
        out += f"[{p}]" if isinstance(p, int) else (f".{p}" if out else str(p))
    return out or "(top level)"


def make_validator():
    import jsonschema
    try:
        schema = json.loads(SCHEMA.read_text())
    except (OSError, json.JSONDecodeError) as e:
        raise ResultsError(f"{SCHEMA}: cannot load the schema: {e}")
    return jsonschema.Draft202012Validator(schema)


def is_added_parameter(error):
    """Is ERROR a run parameter that results/schema.json requires and the file lacks: one that a later
    version started recording (every run records every parameter, so each addition is required)."""
    path = list(error.absolute_path)
    return error.validator == "required" and len(path) == 3 and path[0] == "runs" and path[2] == "parameters"


def load_results(path, validator=None, older=False):
    """The results file at PATH, validated against results/schema.json. OLDER: a file written before
    some run parameters were recorded (a baseline) is accepted without them."""
    import jsonschema
    p = Path(path)
    if not p.is_file():
        raise ResultsError(f"{path}: no such results file")
    try:
        doc = json.loads(p.read_text())
    except (OSError, UnicodeDecodeError) as e:
        raise ResultsError(f"{path}: cannot read: {e}")
    except json.JSONDecodeError as e:
        raise ResultsError(f"{path}: invalid JSON: {e.msg} at line {e.lineno}, column {e.colno}")
    errors = (validator or make_validator()).iter_errors(doc)
    error = jsonschema.exceptions.best_match(e for e in errors if not (older and is_added_parameter(e)))
    if error is not None:
        raise ResultsError(f"{path}: {field_path(error.absolute_path)}: {error.message} (results/schema.json)")
    return doc


def get(d, *keys):
    for k in keys:
        if not isinstance(d, dict) or k not in d:
            return None
        d = d[k]
    return d


# ----------------------------------------------------------------------------------------------
# Equal-error analysis: time against error per method, its Pareto front, time at target errors.

ANALYSIS_VERSION = 1
METHOD_FIELDS = ("backend", "bounds", "range", "interleave")
# Parameters that do not change the problem a method solves: the method's own fields, the
# error bound (the curve's parameter) and what only changes timing or extra outputs.
NOT_PROBLEM = set(METHOD_FIELDS) | {"error_bound", "seed", "seeds", "frames", "warmup", "per_frame_stats",
                                    "time_step", "tile", "cluster_tile", "cluster_slices", "conservative", "list_bits",
                                    "tile_test", "depth_bins", "pixel_test",
                                    "errors"}
BACKEND_ORDER = ["tiled", "clustered", "splatting", "unculled", "reference"]
CULLING = ("tiled", "clustered", "splatting")
# Tokuyoshi & Harada 2017, tiled culling on a GTX 970, 1920x1080, 65536 VPLs, glossy VPLs.
PAPER = {
    "setup": "GTX 970, 1920x1080, 65536 VPLs",
    "bounds": {"alphas": [0.4, 0.2, 0.1, 0.05],
               "sphere_vpls_per_pixel": [53.6, 111.3, 153.1, 156.3],
               "ellipsoid_vpls_per_pixel": [17.5, 17.5, 14.7, 11.4],
               "sphere_tiled_ms": [11.3, 18.2, 22.3, 23.3],
               "ellipsoid_tiled_ms": [7.2, 7.2, 6.6, 6.3]},
    "backends": {"clustered_over_tiled": [1.6, 2.2], "splatting_over_tiled": [2.6, 8.0],
                 "note": "glossy VPLs only"},
}


def median(values):
    values = [v for v in values if v is not None]
    return statistics.median(values) if values else None


def pareto_front(points):
    """The lower convex hull, in log-log, of time against error, of the non-dominated POINTS
    (dicts with positive "error" and "time_ms"), by error ascending. A point another one beats
    in both error and time is dropped, and so is one above the chord of its neighbours."""
    pts = sorted((p for p in points if p["error"] > 0 and p["time_ms"] > 0), key=lambda p: (p["error"], p["time_ms"]))
    pareto, best = [], math.inf
    for p in pts:
        if p["time_ms"] < best:
            pareto.append(p)
            best = p["time_ms"]

    def xy(p):
        return math.log(p["error"]), math.log(p["time_ms"])

    hull = []
    for p in pareto:
        while len(hull) >= 2:
            (ox, oy), (ax, ay), (bx, by) = xy(hull[-2]), xy(hull[-1]), xy(p)
            if (ax - ox) * (by - oy) - (ay - oy) * (bx - ox) > 0:
                break
            hull.pop()
        hull.append(p)
    return hull


def at_error(front, target, key="time_ms", log=True, reach=None):
    """(value of KEY at error TARGET on FRONT, None) by interpolation between the two front
    points around it (log-log when LOG, else linear in KEY against log error); (None, reason)
    when TARGET lies outside what was measured: never extrapolated. Between the front's largest
    error and REACH (the largest error the method measured at all) the front's cheapest point
    is what reaches TARGET: its points beyond were slower."""
    if not front:
        return None, "no points with a positive error and time"
    lo, hi = front[0], front[-1]
    if target < lo["error"]:
        return None, (f"unreachable: below the lowest error measured, {lo['error']:.3g} at delta "
                      f"{lo['error_bound']:.3g}")
    if target > hi["error"]:
        if reach is not None and target <= reach:
            return hi[key], None
        return None, (f"not measured: above the highest error measured, {max(hi['error'], reach or 0):.3g} "
                      f"(no extrapolation)")
    for a, b in zip(front, front[1:] + front[-1:]):
        if a["error"] <= target <= b["error"]:
            if a[key] is None or b[key] is None:
                return None, f"no {key} at the points around it"
            if b["error"] == a["error"]:
                return a[key], None
            f = (math.log(target) - math.log(a["error"])) / (math.log(b["error"]) - math.log(a["error"]))
            if log and a[key] > 0 and b[key] > 0:
                return math.exp(math.log(a[key]) + f * (math.log(b[key]) - math.log(a[key]))), None
            return a[key] + f * (b[key] - a[key]), None
    return None, "not on the front"  # pragma: no cover: the loop covers [lo, hi]


def reach_of(points):
    return max((p["error"] for p in points if p["error"]), default=None)


def choose_targets(fronts, most=6, spacing=1.9):
    """Round target errors (m x 10^k, m in 1, 1.2, 1.5, 2, 3, 5, 7) for FRONTS: first those that
    the most fronts reach (bracket), at least a factor SPACING apart, at most MOST, ascending."""
    spans = [(f[0]["error"], f[-1]["error"]) for f in fronts if f]
    if not spans:
        return []
    lo, hi = min(a for a, _ in spans), max(b for _, b in spans)
    decades = range(math.floor(math.log10(lo)), math.ceil(math.log10(hi)) + 1)
    candidates = [float(f"{m * 10.0 ** k:.3g}") for k in decades for m in (1, 1.2, 1.5, 2, 3, 5, 7)]
    candidates = [t for t in candidates if lo <= t <= hi]
    if not candidates:  # a span narrower than the grid: its middle
        return [float(f"{math.sqrt(lo * hi):.3g}")]
    cover = {t: sum(a <= t <= b for a, b in spans) for t in candidates}
    picked = []
    for t in sorted(candidates, key=lambda t: (-cover[t], t)):
        if len(picked) < most and all(max(t, q) / min(t, q) >= spacing for q in picked):
            picked.append(t)
    return sorted(picked)


def glossy_stats(run):
    """(vpls_per_pixel, fp_vpls_per_pixel) of the glossy VPLs alone (stats.glossy): the paper
    counts glossy VPLs only."""
    return get(run, "stats", "glossy", "vpls_per_pixel"), get(run, "stats", "glossy", "fp_vpls_per_pixel")


def accepted(run):
    """VPLs/pixel that the exact test accepts: the ones that survive the stochastic range."""
    t, fp = get(run, "stats", "vpls_per_pixel"), get(run, "stats", "fp_vpls_per_pixel")
    return t - fp if t is not None and fp is not None else None


def method_of(run):
    p = run["parameters"]
    # Bounds shape only the volumes of glossy VPLs that a backend culls with.
    culls_glossy = run["backend"] in CULLING and "glossy" in (p.get("effects") or ["glossy"])
    return {"backend": run["backend"], "bounds": p.get("bounds") if culls_glossy else None,
            "range": p.get("range"), "interleave": p.get("interleave")}


def method_label(m):
    parts = [m["backend"]]
    if m["bounds"]:
        parts.append(m["bounds"])
    parts += [m["range"], f"N{m['interleave']}"]
    return " ".join(str(x) for x in parts)


def method_order(m):
    b = BACKEND_ORDER.index(m["backend"]) if m["backend"] in BACKEND_ORDER else len(BACKEND_ORDER)
    return (b, m["bounds"] != "ellipsoid", m["range"] != "stochastic", -(m["interleave"] or 0))


def problem_of(run):
    p = {k: v for k, v in run["parameters"].items() if k not in NOT_PROBLEM}
    return {"scene": run["scene"], **p}


def problem_key(problem):
    return json.dumps(problem, sort_keys=True)


def usable(run):
    return (run.get("status") == "ok" and get(run, "error", "indirect", "rmse") is not None
            and get(run, "times_ms", "backend", "median") is not None and "parameters" in run)


def points_of(runs):
    """One point per error bound (and seed): medians over repeats."""
    out = []
    groups = {}
    for i, r in runs:
        groups.setdefault((r["parameters"].get("error_bound"), r["parameters"].get("seed")), []).append((i, r))
    for (delta, seed), g in sorted(groups.items(), key=lambda kv: (kv[0][0] or 0, kv[0][1] or 0)):
        rs = [r for _, r in g]
        out.append({"runs": [i for i, _ in g], "error_bound": delta, "seed": seed,
                    "error": median([get(r, "error", "indirect", "rmse") for r in rs]),
                    "time_ms": median([get(r, "times_ms", "backend", "median") for r in rs]),
                    "vpls_per_pixel": median([get(r, "stats", "vpls_per_pixel") for r in rs]),
                    "accepted_vpls_per_pixel": median([accepted(r) for r in rs]),
                    "glossy_vpls_per_pixel": median([glossy_stats(r)[0] for r in rs]),
                    "mean_rel_bias": median([get(r, "error", "indirect", "mean_rel_bias") for r in rs])})
    return out


def one_factor(a, b):
    """The one method field in which A and B differ, or None (bounds None: either)."""
    diff = [f for f in METHOD_FIELDS if a[f] != b[f] and not (f == "bounds" and None in (a[f], b[f]))]
    return diff[0] if len(diff) == 1 else None


def curves(runs_by_index):
    """problem key -> (problem, {method label: (method, points, front)})."""
    problems = {}
    for i, r in runs_by_index:
        if not usable(r):
            continue
        prob = problem_of(r)
        m = method_of(r)
        entry = problems.setdefault(problem_key(prob), (prob, {}))
        entry[1].setdefault(method_label(m), (m, []))[1].append((i, r))
    out = {}
    for key, (prob, methods) in problems.items():
        out[key] = (prob, {})
        for lab, (m, rs) in methods.items():
            pts = points_of(rs)
            out[key][1][lab] = (m, pts, pareto_front(pts))
    return out


def equal_error(prob, methods, targets=None):
    """The equal-error record of one problem (results/schema.json, analysis.equal_error[])."""
    targets = list(targets) if targets else choose_targets([front for _, _, front in methods.values()])
    order = sorted(methods, key=lambda lab: method_order(methods[lab][0]))
    recs = []
    for lab in order:
        m, pts, front = methods[lab]
        at = []
        for t in targets:
            v, why = at_error(front, t, reach=reach_of(pts))
            at.append({"target": t, "time_ms": v, "reason": why})
        recs.append({"label": lab, "method": m, "points": pts,
                     "front": [pts.index(p) for p in front], "at_targets": at})
    speedups = []
    for ai, a in enumerate(order):
        for b in order[ai + 1:]:
            factor = one_factor(methods[a][0], methods[b][0])
            if factor is None:
                continue
            ta = next(r for r in recs if r["label"] == a)["at_targets"]
            tb = next(r for r in recs if r["label"] == b)["at_targets"]
            for x, y in zip(ta, tb):
                s = y["time_ms"] / x["time_ms"] if x["time_ms"] and y["time_ms"] else None
                why = None if s is not None else "; ".join(f"{lab}: {z['reason']}" for lab, z in ((a, x), (b, y))
                                                          if z["time_ms"] is None)
                speedups.append({"target": x["target"], "method": a, "over": b, "differs_in": factor,
                                 "speedup": s, "reason": why})
    return {"problem": prob, "targets": targets, "methods": recs, "speedups": speedups}


def speedup(ee, target, method, over):
    for s in ee["speedups"]:
        if s["target"] == target and {s["method"], s["over"]} == {method, over}:
            if s["speedup"] is None:
                return None
            return s["speedup"] if s["method"] == method else 1 / s["speedup"]
    return None


def finding_bounds(runs_by_index):
    """(a) sphere against ellipsoid per alpha: glossy VPLs/pixel, FP VPLs/pixel and time."""
    groups = {}
    for i, r in runs_by_index:
        p = r.get("parameters") or {}
        if r.get("status") != "ok" or p.get("alpha") is None or get(r, "stats", "vpls_per_pixel") is None:
            continue
        prob = {k: v for k, v in problem_of(r).items() if k != "alpha"}
        prob.update(backend=r["backend"], range=p.get("range"), interleave=p.get("interleave"),
                    error_bound=p.get("error_bound"))
        groups.setdefault(problem_key(prob), (prob, {}))[1].setdefault(p["alpha"], {}).setdefault(
            p.get("bounds"), []).append((i, r))
    out = []
    for prob, per_alpha in groups.values():
        if not any({"sphere", "ellipsoid"} <= set(b) for b in per_alpha.values()):
            continue
        rows = []
        for alpha in sorted(per_alpha, reverse=True):
            row = {"alpha": alpha}
            for bound in ("sphere", "ellipsoid"):
                rs = per_alpha[alpha].get(bound, [])
                g = [glossy_stats(r) for _, r in rs]
                row[bound] = {"runs": [i for i, _ in rs],
                              "glossy_vpls_per_pixel": median([v for v, _ in g]),
                              "glossy_fp_vpls_per_pixel": median([f for _, f in g]),
                              "time_ms": median([get(r, "times_ms", "backend", "median") for _, r in rs])
                              } if rs else None
            s, e = row["sphere"], row["ellipsoid"]
            row["sphere_over_ellipsoid"] = (s["glossy_vpls_per_pixel"] / e["glossy_vpls_per_pixel"]
                                            if s and e and e["glossy_vpls_per_pixel"] else None)
            k = next((j for j, a in enumerate(PAPER["bounds"]["alphas"]) if abs(a - alpha) < 1e-6), None)
            row["paper"] = None if k is None else {f: PAPER["bounds"][f][k] for f in PAPER["bounds"] if f != "alphas"}
            rows.append(row)
        out.append({"problem": prob, "rows": rows})
    return out


def finding_vpl_count(runs_by_index, all_curves, notes):
    """(b) time, VPLs/pixel and bias against the VPL count (RSM), stochastic and fixed ranges,
    at equal delta and at equal error."""
    groups = {}
    for i, r in runs_by_index:
        if r.get("status") != "ok" or get(r, "times_ms", "backend", "median") is None or "parameters" not in r:
            continue
        p = r["parameters"]
        prob = {k: v for k, v in problem_of(r).items() if k != "rsm"}
        prob.update(backend=r["backend"], bounds=p.get("bounds"), interleave=p.get("interleave"))
        groups.setdefault(problem_key(prob), (prob, []))[1].append((i, r))
    out = []
    for prob, rs in groups.values():
        sizes = {}
        for _, r in rs:
            p = r["parameters"]
            sizes.setdefault((p.get("range"), p.get("error_bound")), set()).add(p.get("rsm"))
        if max(len(v) for v in sizes.values()) < 2:  # no range and delta at two sizes
            continue
        delta_rows = []
        cells = {}
        for i, r in rs:
            p = r["parameters"]
            cells.setdefault((p.get("range"), p.get("error_bound"), p.get("rsm")), []).append((i, r))
        for (rng, delta, rsm), g in sorted(cells.items(), key=lambda kv: (str(kv[0][0]), kv[0][1] or 0, kv[0][2])):
            g_runs = [r for _, r in g]
            delta_rows.append({"range": rng, "error_bound": delta, "rsm": rsm, "runs": [i for i, _ in g],
                               "vpls": median([get(r, "vpls", "generated") for r in g_runs]),
                               "time_ms": median([get(r, "times_ms", "backend", "median") for r in g_runs]),
                               "vpls_per_pixel": median([get(r, "stats", "vpls_per_pixel") for r in g_runs]),
                               "accepted_vpls_per_pixel": median([accepted(r) for r in g_runs]),
                               "glossy_vpls_per_pixel": median([glossy_stats(r)[0] for r in g_runs]),
                               "rmse": median([get(r, "error", "indirect", "rmse") for r in g_runs]),
                               "mean_rel_bias": median([get(r, "error", "indirect", "mean_rel_bias")
                                                        for r in g_runs])})
        # Equal error: each RSM's own front (its own exact reference), at targets all share.
        fronts = []
        for rng in sorted({r["parameters"].get("range") for _, r in rs}, key=str):
            for rsm in sorted({r["parameters"].get("rsm") for _, r in rs}):
                m = {"backend": prob["backend"], "bounds": prob["bounds"], "range": rng,
                     "interleave": prob["interleave"]}
                key = problem_key({**{k: v for k, v in prob.items() if k not in METHOD_FIELDS}, "rsm": rsm})
                c = all_curves.get(key)
                hit = None
                if c:
                    hit = next((v for v in c[1].values() if method_of_eq(v[0], m)), None)
                if hit:
                    fronts.append((rng, rsm, hit[1], hit[2]))
        targets = choose_targets([f for _, _, _, f in fronts], most=3)
        eq_rows = []
        for rng, rsm, pts, front in fronts:
            for t in targets:
                r = reach_of(pts)
                v, why = at_error(front, t, reach=r)
                vpp, _ = at_error(front, t, "vpls_per_pixel", reach=r)
                acc, _ = at_error(front, t, "accepted_vpls_per_pixel", reach=r)
                bias, _ = at_error(front, t, "mean_rel_bias", log=False, reach=r)
                eq_rows.append({"range": rng, "rsm": rsm, "target": t, "time_ms": v, "vpls_per_pixel": vpp,
                                "accepted_vpls_per_pixel": acc, "mean_rel_bias": bias, "reason": why})
        out.append({"problem": prob, "at_equal_delta": delta_rows, "targets": targets, "at_equal_error": eq_rows})
    return out


def method_of_eq(a, b):
    return all(a[f] == b[f] or (f == "bounds" and None in (a[f], b[f])) for f in METHOD_FIELDS)


def finding_backends(equal):
    """(c) splatting, clustered and tiled at equal error: the times and the two ratios."""
    out = []
    for ee in equal:
        labels = {r["label"]: r for r in ee["methods"]}
        for tiled in [r for r in ee["methods"] if r["method"]["backend"] == "tiled" and len(r["points"]) >= 2]:
            m = tiled["method"]
            others = {b: next((r for r in ee["methods"] if r["method"] == {**m, "backend": b}), None)
                      for b in ("clustered", "splatting")}
            if not any(others.values()):
                continue
            rows = []
            for k, t in enumerate(ee["targets"]):
                row = {"target": t, "tiled_ms": tiled["at_targets"][k]["time_ms"]}
                for b, r in others.items():
                    row[f"{b}_ms"] = r["at_targets"][k]["time_ms"] if r else None
                    row[f"{b}_over_tiled"] = speedup(ee, t, tiled["label"], r["label"]) if r else None
                rows.append(row)
            glossy_only = "diffuse" not in (ee["problem"].get("effects") or [])
            out.append({"problem": ee["problem"], "method": m, "glossy_only": glossy_only, "rows": rows,
                        "labels": [tiled["label"]] + [r["label"] for r in others.values()
                                                      if r and r["label"] in labels]})
    return out


def finding_seeds(runs_by_index):
    """(d) error of the K-seed mean against K, and the log-log slope of a least-squares line."""
    out = []
    for i, r in runs_by_index:
        seeds = get(r, "error", "seeds")
        if r.get("status") != "ok" or not isinstance(seeds, list) or len(seeds) < 2:
            continue
        pts = [(s["k"], s["rmse"]) for s in seeds if s.get("rmse")]
        slope = None
        if len(pts) >= 2:
            xs, ys = [math.log(k) for k, _ in pts], [math.log(e) for _, e in pts]
            mx, my = sum(xs) / len(xs), sum(ys) / len(ys)
            slope = sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sum((x - mx) ** 2 for x in xs)
        out.append({"run": i, "problem": problem_of(r), "method": method_of(r), "label": method_label(method_of(r)),
                    "error_bound": r["parameters"].get("error_bound"),
                    "k": [k for k, _ in pts], "rmse": [e for _, e in pts], "slope": slope})
    return out


def analyze(doc, targets=None):
    """The analysis section of results DOC (results/README.md, "Analysis")."""
    runs = list(enumerate(doc["runs"]))
    notes = []
    all_curves = curves(runs)
    equal = [equal_error(prob, methods, targets) for prob, methods in
             sorted(all_curves.values(), key=lambda pm: problem_key(pm[0]))]
    skipped = [i for i, r in runs if r.get("status") == "ok" and not usable(r)]
    if skipped:
        notes.append(f"equal error: {len(skipped)} runs without an error or a time left out (runs {skipped[:10]}"
                     f"{'...' if len(skipped) > 10 else ''})")
    bad = [i for i, r in runs if r.get("status") not in ("ok", None)]
    if bad:
        notes.append(f"runs not ok (failed) left out: {bad[:10]}{'...' if len(bad) > 10 else ''}")
    dev = doc.get("device", {})
    return {"version": ANALYSIS_VERSION,
            "device": f"{dev.get('name', '?')} ({dev.get('driver', '?')})",
            "git_commit": get(doc, "tool", "git_commit"),
            "error_metric": "error.indirect.rmse",
            "time_metric": "times_ms.backend.median",
            "paper": PAPER,
            "notes": notes,
            "equal_error": equal,
            "findings": {"bounds": finding_bounds(runs),
                         "vpl_count": finding_vpl_count(runs, all_curves, notes),
                         "backends": finding_backends(equal),
                         "seeds": finding_seeds(runs)}}
