"""The report's numbers and sentences: how a measured figure, an interval, a ratio or a bias is
printed, and the findings' sentences (the first screen), every number from the analysis."""
import math
import re

from . import analysis, backends as backends_list


def fmt(v, digits=3):
    if v is None:
        return "-"
    if isinstance(v, float):
        if not math.isfinite(v):
            return str(v)
        if v != 0 and (abs(v) < 1e-3 or abs(v) >= 1e5):
            return f"{v:.{digits}g}"
        return f"{v:.{digits}f}"
    return str(v)


def num(v, digits=3):
    """A measured figure as the findings print it: DIGITS significant digits, no exponent from
    1000 up."""
    if v is None:
        return "-"
    return f"{v:.0f}" if abs(v) >= 10 ** digits else f"{v:.{digits}g}"


def exact(v):
    """A figure quoted from the paper, as printed there."""
    return "-" if v is None else f"{v:g}"


def span(pair):
    return f"{exact(pair[0])}-{exact(pair[1])}x"


def times(v):
    return "-" if v is None else f"{v:.2g}x"


def percent(v):
    return "-" if v is None else f"{100 * v:+.1f} %"


def slashes(values, f=num):
    return " / ".join(f(v) for v in values)


def count(v):
    return "-" if v is None else f"{v:.0f}"


def describe(problem):
    """scene (WxH, RSM n) of an analysis problem."""
    return f"{problem['scene']} ({problem.get('width')}x{problem.get('height')}, RSM {problem.get('rsm')})"


def lobes(problem):
    e = [x for x in ("diffuse", "glossy") if x in (problem.get("effects") or [])]
    return {1: f"{e[0]} VPLs only", 2: "diffuse and glossy VPLs"}.get(len(e), "no VPLs")


def interval_text(iv, f=None):
    f = f or num
    return f"[{f(iv[0])}-{f(iv[1])}]" if iv else "[no interval: < 3 repeats]"


def ms(t, iv):
    """A measured time with the min-max interval of its repeats: "12.3 ms [11.9-13.0]"."""
    return "-" if t is None else f"{num(t)} ms {interval_text(iv)}"


def ms_cell(t, iv):
    return "-" if t is None else f"{num(t)} {interval_text(iv)}"


def ratio_text(c):
    """A ratio with its interval: "2.4x [2.1-2.7]"."""
    if not c or c.get("speedup") is None:
        return "-"
    iv = c.get("interval")
    return f"{times(c['speedup'])} [{times(iv[0])[:-1]}-{times(iv[1])}]" if iv else f"{times(c['speedup'])} [no interval]"


def ranking(c, this, other):
    """Who is faster, only where the ratio's interval parts from 1."""
    v = c.get("verdict") if c else None
    if v == "faster":
        return f"{this} faster"
    if v == "slower":
        return f"{other} faster"
    if v == "indistinguishable":
        return "indistinguishable on this device"
    return "not ranked (fewer than 3 repeats)"


def bias_text(b, fixed=False):
    """A bias from K seeds with its interval; the fixed range's is exact (one image for every seed)."""
    if not b:
        return f"bias not measured (fewer than {analysis.MIN_SEEDS} seeds)"
    if b["one_image"]:
        return f"bias {percent(b['mean'])} (every one of {b['k']} seeds renders the same image: exact, no seed noise)"
    verdict = "holds 0: unbiased within it" if b["holds_zero"] else "excludes 0: biased"
    return (f"bias {percent(b['mean'])} [{percent(b['interval'][0])[:-2]}, {percent(b['interval'][1])}] over "
            f"{b['k']} seeds ({verdict})")


def bias_cell(b):
    if not b:
        return "-"
    if b["one_image"]:
        return f"{percent(b['mean'])} (one image)"
    return f"{percent(b['mean'])} [{percent(b['interval'][0])[:-2]}, {percent(b['interval'][1])}]"


def cell(x):
    """A time at a target with its interval, or why there is none, shortly: "unreachable (lowest 0.011)"."""
    if x["time_ms"] is not None:
        return ms_cell(x["time_ms"], x.get("time_interval"))
    if not x["reason"]:
        return "-"
    kind = x["reason"].split(":")[0]
    bound = re.search(r"(\d[\d.e+-]*)", x["reason"].split(":", 1)[-1])
    side = {"unreachable": "lowest"}.get(kind)
    return f"{kind} ({side} {bound.group(1)})" if side and bound else kind


def config_text(row):
    """The configuration of a what-to-use row: backend, bounds, range, interleave, delta, tile."""
    m, p = row["method"], row["point"]
    parts = [m["backend"], f"{m['bounds']} bounds" if m["bounds"] else None, f"{m['range']} range",
             f"interleave {m['interleave']}", f"delta {num(p['error_bound'])}",
             f"tile {p['tile']}" if p.get("tile") else None] + [f"{k} {v}" for k, v in m.get("options", {}).items()]
    return ", ".join(x for x in parts if x)


def quoted_ratios(pb):
    """backend -> the paper's range of its time over tiled's (analysis.PAPER["backends"])."""
    tail = f"_over_{backends_list.BASE}"
    return {k[:-len(tail)]: v for k, v in pb.items() if k.endswith(tail)}


def paper_gap(ratio, paper_range, backend, runs):
    """Where a measured ratio differs from the paper's range by more than 2x: its measured cause
    from the runs' backend reports, or that it is unknown."""
    lo, hi = paper_range
    if ratio is None or lo / 2 <= ratio <= hi * 2:
        return ""
    causes = []
    for r in runs:
        rep = r.get("backend_report") or {}
        if rep.get("conservative") == "emulated":
            causes.append(f"{r['backend']} rasterizes conservatively by emulation (backend_report.conservative: "
                          f"emulated), not in hardware as on the paper's GPU")
        if rep.get("list_bits") == "atomic":
            causes.append(f"{r['backend']} builds its light lists with atomics, not ballots (backend_report.list_bits)")
    causes = sorted(set(causes))
    why = "; ".join(causes) + " (whether that explains it is not measured)" if causes else "cause not known"
    return f" ({backend} / {backends_list.BASE} differs from the paper's by more than 2x: {why})"


def finding_sentences(a, doc_runs, bk):
    """The first screen: every number from the analysis A (times: measured runs, with intervals)."""
    paper = a["paper"]
    iv = a.get("intervals", {})
    out = [f"Measured on {a['device']} (git {str(a.get('git_commit'))[:12]}), {len(doc_runs)} runs; the paper measured "
           f"on a {paper['setup']}. Times: GPU ms of the backend's passes, each the median of a run's timed frames "
           f"(after a warm-up), the median of {iv.get('min_repeats', 3)} or more repeats in [brackets] "
           f"{iv.get('time', '')}; ratios carry [{iv.get('ratio', '')}] and rank two methods only where it excludes 1. "
           f"Error: RMSE of the indirect image against the exact reference. No figure here is interpolated."]
    device = a["device"].split(" (")[0]
    if isinstance(a.get("sizing"), dict):
        out.insert(0, a["sizing"]["sentence"])
    pb = paper["backends"]
    for ee in a["equal_error"]:
        h = analysis.headline(ee, bk)
        if h is None:
            continue
        tiled, p, recs = h
        parts = []
        for b in bk.sort(recs):
            other, d = recs[b]
            name = "the unculled estimate" if bk.kind(b) == "unculled" else b
            gap = ""
            if b in quoted_ratios(pb):
                runs = [doc_runs[i] for r in ee["methods"] if r["label"] in (other, tiled["label"])
                        for q in r["points"] if q["error_bound"] == p["error_bound"] for i in q["runs"]]
                gap = paper_gap(d["speedup"], quoted_ratios(pb)[b], b, runs)
            parts.append(f"{name} {ms(d['over_time_ms'], analysis.point_interval(ee, other, p))}, "
                         f"{ratio_text(d)} tiled's: {ranking(d, 'tiled', name)}{gap}")
        quoted = "tiled " + ", ".join(f"{span(v)} less than {b}" for b, v in quoted_ratios(pb).items())
        out.append(f"Backends, {describe(ee['problem'])} on {device}, {lobes(ee['problem'])}, at delta "
                   f"{num(p['error_bound'])} "
                   f"(RMSE {num(p['error'])}; every backend renders the same image there): tiled ({tiled['label']}) "
                   f"{ms(p['time_ms'], p['time_interval'])}; " + "; ".join(parts) +
                   f". Paper ({pb['note']}, {paper['setup']}): {quoted}.")
        f = analysis.interleave_floor(ee)
        if f:
            n, floor, q, s = f["interleave"], f["floor"], f["below"], f["speedup"]
            text = (f"Interleave {n} does not get below RMSE {num(floor['error'])} on "
                    f"{describe(ee['problem'])} (its lowest error measured, delta {num(floor['error_bound'])}, in "
                    f"{ms(floor['time_ms'], floor['time_interval'])}); without interleaving tiled reaches RMSE "
                    f"{num(q['error'])} in {ms(q['time_ms'], q['time_interval'])} (delta {num(q['error_bound'])})")
            if s:
                text += (f"; at RMSE {num(s['target'])}, which both reach, the fastest measured points give "
                         f"interleave 1 / interleave {n} = {ratio_text(s)}: "
                         f"{ranking(s, f'interleave {n}', 'interleave 1')}")
            out.append(text + ".")
    for f in a["findings"]["bounds"]:
        rows = [r for r in f["rows"] if r["sphere"] and r["spheroid"]]
        if not rows:
            continue
        sp = [r["sphere"] for r in rows]
        el = [r["spheroid"] for r in rows]
        papers = [r["paper"] for r in rows]
        text = (f"Bounds, {f['problem']['scene']} ({f['problem'].get('width')}x{f['problem'].get('height')}, RSM "
                f"{f['problem'].get('rsm')}) on {device}, {f['problem']['backend']}, glossy VPLs/pixel at alpha "
                f"{slashes([r['alpha'] for r in rows])}: spheres {slashes([s['glossy_vpls_per_pixel'] for s in sp])} "
                f"against spheroids (the paper's ellipsoids) {slashes([e['glossy_vpls_per_pixel'] for e in el])} "
                f"({slashes([r['sphere_over_spheroid'] for r in rows], times)} fewer; counts are exact), in "
                f"{' / '.join(ms_cell(s['time_ms'], s['time_interval']) for s in sp)} against "
                f"{' / '.join(ms_cell(e['time_ms'], e['time_interval']) for e in el)} ms: "
                f"{' / '.join(ranking(r['time'], 'spheroids', 'spheres') for r in rows)}")
        narrowed = [r for r in rows if r["ellipsoid"]]
        if narrowed:
            text += (f"; narrowed out of the plane of incidence (--bounds ellipsoid, the default), at alpha "
                     f"{slashes([r['alpha'] for r in narrowed])}: "
                     f"{slashes([r['ellipsoid']['glossy_vpls_per_pixel'] for r in narrowed])} VPLs/pixel "
                     f"({slashes([r['spheroid_over_ellipsoid'] for r in narrowed], times)} fewer than the spheroid), "
                     f"in {' / '.join(ms_cell(r['ellipsoid']['time_ms'], r['ellipsoid']['time_interval']) for r in narrowed)} ms: "
                     f"{' / '.join(ranking(r['narrowing_time'], 'ellipsoids', 'spheroids') for r in narrowed)}")
        if all(papers):
            paper_ratios = [p["sphere_vpls_per_pixel"] / p["ellipsoid_vpls_per_pixel"] for p in papers]
            text += (f"; paper ({paper['setup']}): {slashes([p['sphere_vpls_per_pixel'] for p in papers], exact)} "
                     f"against {slashes([p['ellipsoid_vpls_per_pixel'] for p in papers], exact)} VPLs/pixel "
                     f"({slashes(paper_ratios, times)}), "
                     f"{slashes([p['sphere_tiled_ms'] for p in papers], exact)} against "
                     f"{slashes([p['ellipsoid_tiled_ms'] for p in papers], exact)} ms")
            far = [r["alpha"] for r, q in zip(rows, paper_ratios) if r["sphere_over_spheroid"] and
                   not q / 2 <= r["sphere_over_spheroid"] <= 2 * q]
            if far:
                text += (f"; at alpha {slashes(far)} the sphere/spheroid count ratio differs from the paper's by more "
                         f"than 2x: cause not known (this scene, size and RSM are not the paper's)")
        out.append(text + ".")
    for f in a["findings"]["vpl_count"]:
        s = vpl_count_sentence(f)
        if s:
            out.append(s)
    seeds = a["findings"]["seeds"]
    plain = [f for f in seeds if f["method"]["interleave"] == 1]  # the seeds' own experiment; the rest: (d)'s table
    for f in plain or seeds:
        head = (f"Seeds, {describe(f['problem'])}, {f['label']} at delta {num(f['error_bound'])}: the error of the "
                f"mean of K seeds goes from {num(f['rmse'][0])} at K = {f['k'][0]} to {num(f['rmse'][-1])} at "
                f"K = {f['k'][-1]}")
        if f["fixed_range"]:
            out.append(head + ": with the fixed range xi = 1, so every seed renders the same image and the slope is 0 "
                              f"by construction, not a measurement; its bias against the exact reference: "
                              f"{bias_text(f['bias'])}.")
        else:
            slope_iv = f" [{num(f['slope_interval'][0], 2)}, {num(f['slope_interval'][1], 2)}]" \
                if f["slope_interval"] else ""
            out.append(head + f", log-log slope {num(f['slope'], 2)}{slope_iv} (-0.5: noise only; 0: bias only; "
                              f"{iv.get('slope', '')}, indicative: the K-seed means share seeds); "
                              f"{bias_text(f['bias'])}.")
    return out


def vpl_count_sentence(f):
    rows = f["at_equal_delta"]
    rsms = sorted({r["rsm"] for r in rows})
    ranges = sorted({r["range"] for r in rows}, key=lambda x: x != "stochastic")
    deltas = [d for d in sorted({r["error_bound"] for r in rows if r["error_bound"] is not None})
              if all(any(r["range"] == g and r["rsm"] == n and r["error_bound"] == d for r in rows)
                     for g in ranges for n in (rsms[0], rsms[-1]))]
    if len(rsms) < 2 or not deltas:
        return None
    d = deltas[0]

    def at(g, n):
        return next(r for r in rows if r["range"] == g and r["rsm"] == n and r["error_bound"] == d)

    parts = []
    for g in ranges:
        a, b = at(g, rsms[0]), at(g, rsms[-1])
        counts = ""
        if a["vpls_per_pixel"] is not None and b["vpls_per_pixel"] is not None:
            counts = (f" test {num(a['vpls_per_pixel'])} -> {num(b['vpls_per_pixel'])} VPLs/pixel "
                      f"({num(a['accepted_vpls_per_pixel'])} -> {num(b['accepted_vpls_per_pixel'])} accepted)")
        parts.append(f"{g} ranges{counts} in {ms(a['time_ms'], a['time_interval'])} -> "
                     f"{ms(b['time_ms'], b['time_interval'])}, {bias_text(a['bias'])} -> {bias_text(b['bias'])}")
    a0 = at(ranges[0], rsms[0])
    b0 = at(ranges[0], rsms[-1])
    text = (f"VPL count, {f['problem']['scene']} ({f['problem'].get('width')}x{f['problem'].get('height')}), "
            f"{f['problem']['backend']}, delta {num(d)}, from {count(a0['vpls'])} to {count(b0['vpls'])} VPLs: "
            + "; ".join(parts) + ".")
    eq = [r for r in f["at_equal_error"] if r["time_ms"] is not None]
    if eq:
        t = max({r["target"] for r in eq}, key=lambda t: (sum(r["target"] == t for r in eq), -t))
        cells = [f"{r['range']} RSM {r['rsm']} {ms(r['time_ms'], r['time_interval'])} (RMSE {num(r['error'])})"
                 for r in f["at_equal_error"] if r["target"] == t and r["time_ms"] is not None]
        text += f" Fastest measured points at RMSE <= {num(t)}: " + ", ".join(cells) + "."
    return text
