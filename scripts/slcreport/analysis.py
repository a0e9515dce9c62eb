"""Everything the report and scripts/analyze compute: the equal-error analysis written into results
files (results/README.md, "Analysis") from measured points only (backends that render the same
image compared per error bound, other methods on the Pareto staircase of their measured points,
every time with the interval of its repeats, every bias from K seeds), the paper's findings, and the
searches behind the report's sentences (the headline backend comparison, interleave's error floor,
culling efficiency). Backends by kind from slcreport.backends, never by a list of names here."""
import json
import math
import statistics

from . import backends as backends_list
from .results import get

ANALYSIS_VERSION = 3
METHOD_FIELDS = ("backend", "bounds", "range", "interleave", "options")
# Fields in which two methods may differ and still render the same image: every culling backend
# reproduces the unculled estimate at one error bound, whatever volumes it culls with and however
# its own options cull.
SAME_IMAGE = ("backend", "bounds", "options")
# Parameters that do not change the problem a method solves: the method's own fields, the
# error bound (the curve's parameter), what only changes timing or extra outputs, and every backend's
# own parameters (Backends.parameter_keys: they change VPLs/pixel and time, not the image).
NOT_PROBLEM = set(METHOD_FIELDS) | {"error_bound", "seed", "seeds", "frames", "warmup", "repeats", "per_frame_stats",
                                    "time_step", "errors"}
MIN_REPEATS = 3  # a time's interval needs this many repeats of its timed frames
MIN_SEEDS = 8    # a bias needs this many seeds
TIME_INTERVAL = "min-max over the repeats' medians"
RATIO_INTERVAL = "min of one method's repeats over max of the other's, to max over min"
BIAS_INTERVAL = "95 % Student-t interval of the mean over the seeds"
SLOPE_INTERVAL = "95 % Student-t interval of the least-squares slope"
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
# Two-sided 95 % quantiles of Student's t by degrees of freedom (beyond 30: the normal's).
T975 = {1: 12.706, 2: 4.303, 3: 3.182, 4: 2.776, 5: 2.571, 6: 2.447, 7: 2.365, 8: 2.306, 9: 2.262, 10: 2.228,
        12: 2.179, 15: 2.131, 20: 2.086, 30: 2.042}


def t975(df):
    return T975[max(k for k in T975 if k <= df)] if df <= 30 else 1.96


def median(values):
    values = [v for v in values if v is not None]
    return statistics.median(values) if values else None


def run_time(run):
    """(time, interval, repeats) of RUN's backend passes: with R >= MIN_REPEATS repeats, the median
    of the repeats' medians (for odd R one of them: a measured time) and their min and max; else
    the one median and no interval."""
    t = get(run, "times_ms", "backend") or {}
    reps = t.get("repeats")
    if isinstance(reps, list) and len(reps) >= MIN_REPEATS:
        return statistics.median_low(reps), [min(reps), max(reps)], len(reps)
    return t.get("median"), None, len(reps) if isinstance(reps, list) else 1


def ratio_interval(a, b):
    """Interval of the ratio b / a from the time intervals A and B (min-max over repeats): holds the
    ratio of the true times whenever each interval holds its own."""
    if not a or not b or a[1] <= 0 or a[0] <= 0:
        return None
    return [b[0] / a[1], b[1] / a[0]]


def verdict(interval):
    """'faster' when the ratio (time of the other / time of this one) is > 1 over its whole interval,
    'slower' when < 1, 'indistinguishable' when the interval holds 1, None without an interval."""
    if interval is None:
        return None
    return "faster" if interval[0] > 1 else "slower" if interval[1] < 1 else "indistinguishable"


def seed_bias(run):
    """The bias of RUN's estimate from K >= MIN_SEEDS seeds (error.seed_bias: each seed's
    mean_rel_bias; the K-seed mean image has their mean as its bias): mean, interval, K, and
    whether the seeds rendered one image (the fixed range: no seed noise, the bias is exact)."""
    vals = get(run, "error", "seed_bias")
    if not isinstance(vals, list) or len(vals) < MIN_SEEDS or any(v is None for v in vals):
        return None
    k, mean = len(vals), statistics.fmean(vals)
    half = t975(k - 1) * statistics.stdev(vals) / math.sqrt(k)
    lo, hi = mean - half, mean + half
    return {"k": k, "mean": mean, "interval": [lo, hi], "holds_zero": lo <= 0 <= hi,
            "one_image": max(vals) == min(vals)}


def glossy_stats(run):
    """(vpls_per_pixel, fp_vpls_per_pixel) of the glossy VPLs alone (stats.glossy): the paper
    counts glossy VPLs only."""
    return get(run, "stats", "glossy", "vpls_per_pixel"), get(run, "stats", "glossy", "fp_vpls_per_pixel")


def accepted(run):
    """VPLs/pixel that the exact test accepts: the ones that survive the stochastic range."""
    t, fp = get(run, "stats", "vpls_per_pixel"), get(run, "stats", "fp_vpls_per_pixel")
    return t - fp if t is not None and fp is not None else None


def method_of(run, bk):
    p = run["parameters"]
    # Bounds shape only the volumes of glossy VPLs that a backend culls with.
    culls_glossy = bk.culls(run["backend"]) and "glossy" in (p.get("effects") or ["glossy"])
    # The backend's own options that differ from their defaults (an older record lacks newer ones:
    # they were the default): a variant of the backend is a method of its own.
    own = bk.defaults(run["backend"])
    options = {k: p[k] for k in sorted(own) if k in p and p[k] != own[k]}
    return {"backend": run["backend"], "bounds": p.get("bounds") if culls_glossy else None,
            "range": p.get("range"), "interleave": p.get("interleave"), "options": options}


def options_text(options):
    """A method's own options as its label names them: ["tile_test=all", ...]."""
    return [f"{k}={v}" for k, v in options.items()]


def method_label(m):
    parts = [m["backend"]]
    if m["bounds"]:
        parts.append(m["bounds"])
    parts += [m["range"], f"N{m['interleave']}"] + options_text(m.get("options", {}))
    return " ".join(str(x) for x in parts)


def method_order(m, bk):
    options = m.get("options", {})
    return (bk.order(m["backend"]), m["bounds"] != "ellipsoid", m["range"] != "stochastic", -(m["interleave"] or 0),
            len(options), json.dumps(options, sort_keys=True))


def problem_of(run, bk):
    drop = NOT_PROBLEM | bk.parameter_keys()
    p = {k: v for k, v in run["parameters"].items() if k not in drop}
    return {"scene": run["scene"], **p}


def problem_key(problem):
    return json.dumps(problem, sort_keys=True)


def usable(run):
    return (run.get("status") == "ok" and get(run, "error", "indirect", "rmse") is not None
            and get(run, "times_ms", "backend", "median") is not None and "parameters" in run)


def tile_of(run, bk):
    """The tile side the run's backend used (sub-image pixels), None for backends without tiles."""
    key = bk.tile_key(run["backend"])
    return run["parameters"].get(key) if key else None


def point_of(i, run, bk, runs=None):
    """One measured point: RUN (index I) with its error, time, interval and counts. RUNS: every run
    at this point (I is the one of median time)."""
    t, interval, repeats = run_time(run)
    p = run["parameters"]
    return {"runs": runs or [i], "run": i, "error_bound": p.get("error_bound"), "seed": p.get("seed"),
            "error": get(run, "error", "indirect", "rmse"), "time_ms": t, "time_interval": interval,
            "repeats": repeats, "tile": tile_of(run, bk),
            "vpls_per_pixel": get(run, "stats", "vpls_per_pixel"), "accepted_vpls_per_pixel": accepted(run),
            "glossy_vpls_per_pixel": glossy_stats(run)[0],
            "mean_rel_bias": get(run, "error", "indirect", "mean_rel_bias"), "bias": seed_bias(run)}


def points_of(runs, bk):
    """One point per error bound (and seed): where several runs measured it, the one of median time."""
    groups = {}
    for i, r in runs:
        groups.setdefault((r["parameters"].get("error_bound"), r["parameters"].get("seed")), []).append((i, r))
    out = []
    for _, g in sorted(groups.items(), key=lambda kv: (kv[0][0] or 0, kv[0][1] or 0)):
        i, r = sorted(g, key=lambda ir: run_time(ir[1])[0])[(len(g) - 1) // 2]
        out.append(point_of(i, r, bk, [j for j, _ in g]))
    return out


def staircase(points):
    """The Pareto staircase of measured POINTS: those no other point beats in both error and time,
    by error ascending (so time descending). Nothing between them is interpolated."""
    pts = sorted((p for p in points if p["error"] is not None and p["time_ms"] is not None),
                 key=lambda p: (p["error"], p["time_ms"]))
    out, best = [], math.inf
    for p in pts:
        if p["time_ms"] < best:
            out.append(p)
            best = p["time_ms"]
    return out


def at_error(stair, target):
    """(the fastest measured point of the staircase STAIR with error <= TARGET, None), or (None,
    reason) when no point is that accurate."""
    if not stair:
        return None, "no points with an error and a time"
    ok = [p for p in stair if p["error"] <= target]
    if not ok:
        lo = stair[0]
        return None, f"unreachable: below the lowest error measured, {lo['error']:.3g} at delta {lo['error_bound']:.3g}"
    return min(ok, key=lambda p: p["time_ms"]), None


def choose_targets(stairs, most=6, spacing=1.9):
    """Round target errors (m x 10^k, m in 1, 1.2, 1.5, 2, 3, 5, 7) for STAIRS: first those that
    the most staircases reach (at or above their lowest error, at or below their highest), at least
    a factor SPACING apart, at most MOST, ascending."""
    spans = [(f[0]["error"], f[-1]["error"]) for f in stairs if f]
    if not spans:
        return []
    lo, hi = min(a for a, _ in spans), max(b for _, b in spans)
    if lo <= 0:  # an exact method: its error 0 bounds nothing
        lo = min((x for a, b in spans for x in (a, b) if x > 0), default=None)
        if lo is None:
            return []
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


def one_factor(a, b):
    """The one method field in which A and B differ, or None (bounds None: either)."""
    diff = [f for f in METHOD_FIELDS if a[f] != b[f] and not (f == "bounds" and None in (a[f], b[f]))]
    return diff[0] if len(diff) == 1 else None


def comparison(a, b):
    """B's time over A's (A's speed-up over B) of the points A and B, with its interval and verdict."""
    ratio = b["time_ms"] / a["time_ms"] if a["time_ms"] and b["time_ms"] else None
    interval = ratio_interval(a["time_interval"], b["time_interval"]) if ratio is not None else None
    return {"speedup": ratio, "interval": interval, "verdict": verdict(interval)}


def curves(runs_by_index, bk):
    """problem key -> (problem, {method label: (method, points, staircase)})."""
    problems = {}
    for i, r in runs_by_index:
        if not usable(r):
            continue
        prob = problem_of(r, bk)
        m = method_of(r, bk)
        entry = problems.setdefault(problem_key(prob), (prob, {}))
        entry[1].setdefault(method_label(m), (m, []))[1].append((i, r))
    out = {}
    for key, (prob, methods) in problems.items():
        out[key] = (prob, {})
        for lab, (m, rs) in methods.items():
            pts = points_of(rs, bk)
            out[key][1][lab] = (m, pts, staircase(pts))
    return out


def equal_error(prob, methods, bk, targets=None):
    """The equal-error record of one problem (results/schema.json, analysis.equal_error[])."""
    targets = list(targets) if targets else choose_targets([stair for _, _, stair in methods.values()])
    order = sorted(methods, key=lambda lab: method_order(methods[lab][0], bk))
    recs = []
    for lab in order:
        m, pts, stair = methods[lab]
        at = []
        for t in targets:
            p, why = at_error(stair, t)
            at.append({"target": t, "point": pts.index(p) if p else None, "time_ms": p["time_ms"] if p else None,
                       "time_interval": p["time_interval"] if p else None, "reason": why})
        recs.append({"label": lab, "method": m, "points": pts, "staircase": [pts.index(p) for p in stair],
                     "at_targets": at})
    by_label = {r["label"]: r for r in recs}
    speedups, per_delta = [], []
    for ai, a in enumerate(order):
        for b in order[ai + 1:]:
            factor = one_factor(methods[a][0], methods[b][0])
            if factor is None:
                continue
            ra, rb = by_label[a], by_label[b]
            for x, y in zip(ra["at_targets"], rb["at_targets"]):
                if x["point"] is None or y["point"] is None:
                    why = "; ".join(f"{lab}: {z['reason']}" for lab, z in ((a, x), (b, y)) if z["point"] is None)
                    c = {"speedup": None, "interval": None, "verdict": None}
                else:
                    why = None
                    c = comparison(ra["points"][x["point"]], rb["points"][y["point"]])
                speedups.append({"target": x["target"], "method": a, "over": b, "differs_in": factor, **c,
                                 "reason": why})
            if factor not in SAME_IMAGE:
                continue
            other = {(p["error_bound"], p["seed"]): p for p in rb["points"]}
            for p in ra["points"]:
                q = other.get((p["error_bound"], p["seed"]))
                if q is not None:
                    per_delta.append({"error_bound": p["error_bound"], "seed": p["seed"], "error": p["error"],
                                      "method": a, "over": b, "differs_in": factor, "time_ms": p["time_ms"],
                                      "over_time_ms": q["time_ms"], **comparison(p, q)})
    return {"problem": prob, "targets": targets, "methods": recs, "speedups": speedups, "per_delta": per_delta}


def speedup(ee, target, method, over):
    """The speed-up record of METHOD over OVER at TARGET (inverted when stored the other way)."""
    for s in ee["speedups"]:
        if s["target"] == target and {s["method"], s["over"]} == {method, over}:
            return s if s["method"] == method else invert(s)
    return None


def invert(c):
    out = dict(c)
    out["speedup"] = 1 / c["speedup"] if c["speedup"] else None
    out["interval"] = [1 / c["interval"][1], 1 / c["interval"][0]] if c["interval"] else None
    out["verdict"] = verdict(out["interval"])
    out["method"], out["over"] = c.get("over"), c.get("method")
    return out


def best_at(ee, target):
    """(method record, point) of the fastest measured point of any method in EE with error <= TARGET."""
    best = None
    for r in ee["methods"]:
        for p in r["points"]:
            if p["error"] is not None and p["time_ms"] is not None and p["error"] <= target:
                if best is None or p["time_ms"] < best[1]["time_ms"]:
                    best = (r, p)
    return best


def what_to_use(equal):
    """Per problem and target error, the fastest measured configuration that meets it."""
    out = []
    for ee in equal:
        if not any(len(r["points"]) >= 2 for r in ee["methods"]):
            continue
        rows = []
        for t in ee["targets"]:
            hit = best_at(ee, t)
            if hit is None:
                rows.append({"target": t, "label": None, "method": None, "point": None})
                continue
            r, p = hit
            rows.append({"target": t, "label": r["label"], "method": r["method"], "point": p})
        out.append({"problem": ee["problem"], "rows": rows})
    return out


def finding_bounds(runs_by_index, bk):
    """(a) sphere against spheroid per alpha, the paper's two volumes (its "ellipsoid" is the spheroid), and
    the ellipsoid narrowed out of the plane of incidence where measured: glossy VPLs/pixel, FP VPLs/pixel, time."""
    groups = {}
    for i, r in runs_by_index:
        p = r.get("parameters") or {}
        if r.get("status") != "ok" or p.get("alpha") is None or get(r, "stats", "vpls_per_pixel") is None:
            continue
        prob = {k: v for k, v in problem_of(r, bk).items() if k != "alpha"}
        prob.update(backend=r["backend"], range=p.get("range"), interleave=p.get("interleave"),
                    error_bound=p.get("error_bound"))
        groups.setdefault(problem_key(prob), (prob, {}))[1].setdefault(p["alpha"], {}).setdefault(
            p.get("bounds"), []).append((i, r))
    out = []
    for prob, per_alpha in groups.values():
        if not any({"sphere", "spheroid"} <= set(b) for b in per_alpha.values()):
            continue
        rows = []
        for alpha in sorted(per_alpha, reverse=True):
            row = {"alpha": alpha}
            for bound in ("sphere", "spheroid", "ellipsoid"):
                rs = per_alpha[alpha].get(bound, [])
                if not rs:
                    row[bound] = None
                    continue
                i, r = sorted(rs, key=lambda ir: run_time(ir[1])[0])[(len(rs) - 1) // 2]
                t, interval, _ = run_time(r)
                vpp, fp = glossy_stats(r)
                row[bound] = {"runs": [j for j, _ in rs], "run": i, "glossy_vpls_per_pixel": vpp,
                              "glossy_fp_vpls_per_pixel": fp, "time_ms": t, "time_interval": interval}
            s, p, e = row["sphere"], row["spheroid"], row["ellipsoid"]
            row["sphere_over_spheroid"] = (s["glossy_vpls_per_pixel"] / p["glossy_vpls_per_pixel"]
                                           if s and p and p["glossy_vpls_per_pixel"] else None)
            row["time"] = comparison(p, s) if s and p else None  # the spheroid's speed-up over the sphere
            row["spheroid_over_ellipsoid"] = (p["glossy_vpls_per_pixel"] / e["glossy_vpls_per_pixel"]
                                              if p and e and e["glossy_vpls_per_pixel"] else None)
            row["narrowing_time"] = comparison(e, p) if p and e else None  # the ellipsoid's over the spheroid
            k = next((j for j, a in enumerate(PAPER["bounds"]["alphas"]) if abs(a - alpha) < 1e-6), None)
            row["paper"] = None if k is None else {f: PAPER["bounds"][f][k] for f in PAPER["bounds"] if f != "alphas"}
            rows.append(row)
        out.append({"problem": prob, "rows": rows})
    return out


def finding_vpl_count(runs_by_index, all_curves, bk):
    """(b) time, VPLs/pixel and bias against the VPL count (RSM), stochastic and fixed ranges,
    at equal delta and at equal error."""
    groups = {}
    for i, r in runs_by_index:
        if r.get("status") != "ok" or get(r, "times_ms", "backend", "median") is None or "parameters" not in r:
            continue
        p = r["parameters"]
        prob = {k: v for k, v in problem_of(r, bk).items() if k != "rsm"}
        prob.update(backend=r["backend"], bounds=p.get("bounds"), interleave=p.get("interleave"),
                    options=method_of(r, bk)["options"])
        groups.setdefault(problem_key(prob), (prob, []))[1].append((i, r))
    out = []
    for prob, rs in groups.values():
        sizes = {}
        for _, r in rs:
            p = r["parameters"]
            sizes.setdefault((p.get("range"), p.get("error_bound")), set()).add(p.get("rsm"))
        if max(len(v) for v in sizes.values()) < 2:  # no range and delta at two sizes
            continue
        cells = {}
        for i, r in rs:
            p = r["parameters"]
            cells.setdefault((p.get("range"), p.get("error_bound"), p.get("rsm")), []).append((i, r))
        delta_rows = []
        for (rng, delta, rsm), g in sorted(cells.items(), key=lambda kv: (str(kv[0][0]), kv[0][1] or 0, kv[0][2])):
            i, r = sorted(g, key=lambda ir: run_time(ir[1])[0])[(len(g) - 1) // 2]
            pt = point_of(i, r, bk, [j for j, _ in g])
            delta_rows.append({"range": rng, "error_bound": delta, "rsm": rsm, "runs": pt["runs"], "run": i,
                               "vpls": get(r, "vpls", "generated"), "time_ms": pt["time_ms"],
                               "time_interval": pt["time_interval"], "vpls_per_pixel": pt["vpls_per_pixel"],
                               "accepted_vpls_per_pixel": pt["accepted_vpls_per_pixel"],
                               "glossy_vpls_per_pixel": pt["glossy_vpls_per_pixel"], "rmse": pt["error"],
                               "bias": pt["bias"]})
        # Equal error: each RSM's own staircase (its own exact reference), at targets all share.
        stairs = []
        for rng in sorted({r["parameters"].get("range") for _, r in rs}, key=str):
            for rsm in sorted({r["parameters"].get("rsm") for _, r in rs}):
                m = {"backend": prob["backend"], "bounds": prob["bounds"], "range": rng,
                     "interleave": prob["interleave"], "options": prob["options"]}
                key = problem_key({**{k: v for k, v in prob.items() if k not in METHOD_FIELDS}, "rsm": rsm})
                c = all_curves.get(key)
                hit = next((v for v in c[1].values() if method_of_eq(v[0], m)), None) if c else None
                if hit:
                    stairs.append((rng, rsm, hit[2]))
        targets = choose_targets([f for _, _, f in stairs], most=3)
        eq_rows = []
        for rng, rsm, stair in stairs:
            for t in targets:
                p, why = at_error(stair, t)
                eq_rows.append({"range": rng, "rsm": rsm, "target": t, "reason": why,
                                **({k: p[k] for k in ("run", "error", "error_bound", "time_ms", "time_interval",
                                                      "vpls_per_pixel", "accepted_vpls_per_pixel", "bias")}
                                   if p else {"time_ms": None, "time_interval": None})})
        out.append({"problem": prob, "at_equal_delta": delta_rows, "targets": targets, "at_equal_error": eq_rows})
    return out


def method_of_eq(a, b):
    return all(a[f] == b[f] or (f == "bounds" and None in (a[f], b[f])) for f in METHOD_FIELDS)


def finding_backends(equal, bk):
    """(c) every culling backend against tiled (the paper's) per error bound: they render the same
    image there, so their measured times compare directly (with the intervals of their repeats).
    Rows: tiled_ms, tiled_interval and per other backend B: B_ms, B_interval, B_over_tiled."""
    base = backends_list.BASE
    out = []
    for ee in equal:
        for tiled in [r for r in ee["methods"] if r["method"]["backend"] == base]:
            m = tiled["method"]
            others = {b: r for b in bk.of_kind("culling") if b != base
                      for r in [next((r for r in ee["methods"] if r["method"] == {**m, "backend": b}), None)] if r}
            if not others:
                continue
            rows = []
            for p in tiled["points"]:
                row = {"error_bound": p["error_bound"], "error": p["error"], f"{base}_ms": p["time_ms"],
                       f"{base}_interval": p["time_interval"]}
                for b, r in others.items():
                    q = next((q for q in r["points"] if (q["error_bound"], q["seed"]) == (p["error_bound"], p["seed"])),
                             None)
                    row[f"{b}_ms"] = q["time_ms"] if q else None
                    row[f"{b}_interval"] = q["time_interval"] if q else None
                    row[f"{b}_over_{base}"] = comparison(p, q) if q else None
                if any(row[f"{b}_ms"] is not None for b in others):
                    rows.append(row)
            if not rows:
                continue
            glossy_only = "diffuse" not in (ee["problem"].get("effects") or [])
            out.append({"problem": ee["problem"], "method": m, "glossy_only": glossy_only, "rows": rows,
                        "labels": [tiled["label"]] + [r["label"] for r in others.values()]})
    return out


def compared_backends(finding):
    """The backends a finding_backends record compares with tiled, in its rows' order."""
    tail = f"_over_{backends_list.BASE}"
    return [k[:-len(tail)] for k in finding["rows"][0] if k.endswith(tail)] if finding["rows"] else []


def slope_fit(ks, errors):
    """Least-squares slope of log ERRORS against log KS and its 95 % t-interval (None below 3 points).
    The K-seed means share seeds, so the points are not independent: the interval is indicative."""
    xs, ys = [math.log(k) for k in ks], [math.log(e) for e in errors]
    n = len(xs)
    mx, my = sum(xs) / n, sum(ys) / n
    sxx = sum((x - mx) ** 2 for x in xs)
    slope = sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sxx
    if n < 3:
        return slope, None
    resid = sum((y - my - slope * (x - mx)) ** 2 for x, y in zip(xs, ys))
    half = t975(n - 2) * math.sqrt(resid / (n - 2) / sxx)
    return slope, [slope - half, slope + half]


def finding_seeds(runs_by_index, bk):
    """(d) error of the K-seed mean against K, its log-log slope with an interval, and the bias over
    the K seeds. With the fixed range every seed renders one image (xi = 1): the slope is 0 by
    construction, not a measurement."""
    out = []
    for i, r in runs_by_index:
        seeds = get(r, "error", "seeds")
        if r.get("status") != "ok" or not isinstance(seeds, list) or len(seeds) < 2:
            continue
        pts = [(s["k"], s["rmse"]) for s in seeds if s.get("rmse")]
        fixed = r["parameters"].get("range") == "fixed"
        slope, interval = slope_fit([k for k, _ in pts], [e for _, e in pts]) if len(pts) >= 2 and not fixed \
            else (None, None)
        m = method_of(r, bk)
        out.append({"run": i, "problem": problem_of(r, bk), "method": m, "label": method_label(m),
                    "error_bound": r["parameters"].get("error_bound"), "fixed_range": fixed,
                    "k": [k for k, _ in pts], "rmse": [e for _, e in pts], "slope": slope, "slope_interval": interval,
                    "bias": seed_bias(r)})
    return out


def analyze(doc, targets=None, bk=None):
    """The analysis section of results DOC (results/README.md, "Analysis"). BK: the backends
    (default: slcreport.backends.load([DOC]))."""
    bk = bk or backends_list.load([doc])
    runs = list(enumerate(doc["runs"]))
    notes = []
    all_curves = curves(runs, bk)
    equal = [equal_error(prob, methods, bk, targets) for prob, methods in
             sorted(all_curves.values(), key=lambda pm: problem_key(pm[0]))]
    skipped = [i for i, r in runs if r.get("status") == "ok" and not usable(r)]
    if skipped:
        notes.append(f"equal error: {len(skipped)} runs without an error or a time left out (runs {skipped[:10]}"
                     f"{'...' if len(skipped) > 10 else ''})")
    bad = [i for i, r in runs if r.get("status") not in ("ok", None)]
    if bad:
        notes.append(f"runs not ok (failed) left out: {bad[:10]}{'...' if len(bad) > 10 else ''}")
    few = [i for i, r in runs if r.get("status") == "ok" and "times_ms" in r and run_time(r)[1] is None]
    if few:
        notes.append(f"{len(few)} runs timed fewer than {MIN_REPEATS} repeats: their times carry no interval and "
                     f"rank nothing (runs {few[:10]}{'...' if len(few) > 10 else ''})")
    dev = doc.get("device", {})
    return {"version": ANALYSIS_VERSION,
            "device": f"{dev.get('name', '?')} ({dev.get('driver', '?')})",
            "git_commit": get(doc, "tool", "git_commit"),
            "error_metric": "error.indirect.rmse",
            "time_metric": "times_ms.backend.repeats",
            "intervals": {"time": TIME_INTERVAL, "ratio": RATIO_INTERVAL, "bias": BIAS_INTERVAL,
                          "slope": SLOPE_INTERVAL, "min_repeats": MIN_REPEATS, "min_seeds": MIN_SEEDS},
            "paper": PAPER,
            "notes": notes,
            "equal_error": equal,
            "findings": {"bounds": finding_bounds(runs, bk),
                         "vpl_count": finding_vpl_count(runs, all_curves, bk),
                         "backends": finding_backends(equal, bk),
                         "seeds": finding_seeds(runs, bk),
                         "what_to_use": what_to_use(equal)}}


def culling_efficiency(times, vpls, backend, bk):
    """BACKEND's speed-up over the unculled estimate (median backend ms) over its VPLs/px reduction,
    in one configuration (TIMES, VPLS: backend -> figure); None for a backend that does not cull or
    without both figures."""
    base = bk.unculled()
    if not bk.culls(backend) or base is None or not all(
            (d.get(b) or 0) > 0 for d in (times, vpls) for b in (backend, base)):
        return None
    return (times[base] / times[backend]) / (vpls[base] / vpls[backend])


def headline(ee, bk):
    """(tiled record, point, {backend: (label, per-delta record)}) where tiled is measured beside the
    most other backends (culling or unculled) at one error bound (ties: the smallest bound): the
    problem's backend sentence; None without such a point."""
    best = None
    for tiled in sorted((r for r in ee["methods"] if r["method"]["backend"] == backends_list.BASE),
                        key=lambda r: method_order(r["method"], bk)):
        for p in tiled["points"]:
            recs = {}
            for d in ee["per_delta"]:
                if d["differs_in"] != "backend" or (d["error_bound"], d["seed"]) != (p["error_bound"], p["seed"]):
                    continue
                if d["method"] == tiled["label"]:
                    other = d["over"]
                elif d["over"] == tiled["label"]:
                    other, d = d["method"], invert(d)
                else:
                    continue
                backend = other.split()[0]
                if bk.kind(backend) in ("culling", "unculled"):
                    recs[backend] = (other, d)
            score = (len(recs), -(p["error_bound"] or 0))
            if recs and (best is None or score > best[0]):
                best = (score, tiled, p, recs)
    return best[1:] if best else None


def interleave_floor(ee):
    """Interleave's error floor on one problem: the lowest error tiled reaches with interleave N > 1
    (stochastic ranges), the fastest point without interleaving below it, and the speed-up at the most
    accurate target both reach. None where either is not measured or nothing gets below the floor."""
    base = backends_list.BASE
    n8 = next((r for r in ee["methods"] if r["method"]["backend"] == base and r["method"]["interleave"] > 1
               and r["method"]["range"] == "stochastic"), None)
    n1 = next((r for r in ee["methods"] if n8 and r["method"] == {**n8["method"], "interleave": 1}), None)
    if not (n8 and n1 and n8["staircase"] and n1["staircase"]):
        return None
    floor = n8["points"][n8["staircase"][0]]
    below = [n1["points"][i] for i in n1["staircase"] if n1["points"][i]["error"] < floor["error"]]
    if not below:
        return None
    both = [s for s in ee["speedups"] if {s["method"], s["over"]} == {n8["label"], n1["label"]}
            and s["speedup"] is not None]
    s = min(both, key=lambda s: s["target"]) if both else None  # the most accurate target both reach
    return {"interleave": n8["method"]["interleave"], "floor": floor, "below": min(below, key=lambda q: q["time_ms"]),
            "speedup": (s if s["method"] == n8["label"] else invert(s)) if s else None}


def point_interval(ee, label, p):
    """The interval of LABEL's point at P's error bound and seed."""
    r = next((r for r in ee["methods"] if r["label"] == label), None)
    q = next((q for q in r["points"] if (q["error_bound"], q["seed"]) == (p["error_bound"], p["seed"])), None) if r \
        else None
    return q["time_interval"] if q else None
