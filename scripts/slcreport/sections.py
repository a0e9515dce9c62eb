"""The report's sections, in order. A section with no data in the files writes nothing and returns
False; the report lists those in one line at its end ("Not in this file: ...")."""
import json

from . import analysis, figures
from . import backends as backends_list
from .document import Doc, Img
from .images import KEY, GAMMA, counts_png, error_png, exposure_for, png_bytes, read_exr, robust_max, tone_map
from .prose import (bias_cell, cell, config_text, count, describe, exact, finding_sentences, fmt,
                    interval_text, lobes, ms_cell, num, quoted_ratios, ranking, ratio_text, slashes, span,
                    times, vpl_count_sentence)
from .results import Run

MAX_GRIDS = 24  # image grids shown at most
MAX_LINES = 16  # runs per per-frame plot at most
TITLES = {"findings": "Findings", "device": "Device and build", "equal-error": "Time at equal error",
          "bounds": "(a) Sphere against spheroid (the paper's ellipsoid) bounds per roughness",
          "vplcount": "(b) Time, VPLs/pixel and bias against VPL count, stochastic and fixed ranges",
          "backends": "(c) Culling backends against tiled per error bound (the same image)",
          "seeds": "(d) Error of the K-seed mean against K", "times": "Backend times per scene", "images": "Images",
          "frames": "Per-frame times", "temporal": "Temporal stability"}


class Context:
    """What every section reads: the files, their runs, the backends and each file's analysis."""

    def __init__(self, files):
        self.files = files
        self.bk = backends_list.load([d for _, d in files])
        self.runs = [Run(r, i, p, j) for i, (p, d) in enumerate(files) for j, r in enumerate(d["runs"])]
        self.multi_file = len(files) > 1
        # (path, analysis, stored) per file: the file's own `analysis`, else one computed here.
        self.analyses = [(p, d["analysis"], True) if isinstance(d.get("analysis"), dict) and
                         d["analysis"].get("version") == analysis.ANALYSIS_VERSION else
                         (p, analysis.analyze(d, bk=self.bk), False) for p, d in files]

    def by_scene(self, runs):
        return group(runs, lambda r: r.scene)

    def shown(self, runs):
        """RUNS as a plot shows them: by backend, file and index, at most MAX_LINES."""
        return sorted(runs, key=lambda r: (self.bk.order(r.backend), r.src, r.index))[:MAX_LINES]


def h2(doc, anchor):
    doc.h2(TITLES[anchor], anchor)


def paper_findings(doc, c, kind, anchor):
    """The (analysis, finding) pairs of KIND over the analyses, under the heading ANCHOR; none, and no
    heading, where no analysis has one."""
    found = [(a, f) for _, a, _ in c.analyses for f in a["findings"][kind]]
    if found:
        h2(doc, anchor)
    return found


def varying(runs, drop=()):
    """Parameters (minus DROP) whose values differ among RUNS."""
    keys = sorted({k for r in runs for k in r.params if k not in drop})
    return [k for k in keys if len({json.dumps(r.params.get(k), sort_keys=True) for r in runs}) > 1]


def label(run, keys, multi_file):
    parts = [f"{k}={fmt(run.params.get(k), 4) if isinstance(run.params.get(k), float) else run.params.get(k)}"
             for k in keys]
    if multi_file:
        parts.insert(0, f"[{run.src + 1}]")
    return " ".join(parts) or "default"


def group(runs, key):
    out = {}
    for r in runs:
        out.setdefault(key(r), []).append(r)
    return out


def short_backend(backend, status):
    return backend if status == "ok" else f"{backend} ({status})"


def section_findings(doc, c):
    h2(doc, "findings")
    for path, a, stored in c.analyses:
        if c.multi_file:
            doc.h3(str(path))
        if not stored:
            doc.p(f"{path}: no analysis section in the file (scripts/analyze writes it): computed for this report.",
                  note=True)
        doc_runs = next(d for p, d in c.files if p == path)["runs"]
        for s in finding_sentences(a, doc_runs, c.bk):
            doc.p(s)
        use = [(f, r) for f in a["findings"].get("what_to_use", []) for r in f["rows"]]
        if use:
            doc.p("What to use: per problem and target error, the fastest measured configuration that meets it "
                  "(its own time, interval and error; nothing interpolated).")
            doc.table(["problem", "RMSE at most", "fastest measured configuration", "ms [min-max over repeats]",
                       "RMSE measured"],
                      [[describe(f["problem"]), num(r["target"]), config_text(r) if r["point"] else "none measured",
                        ms_cell(r["point"]["time_ms"], r["point"]["time_interval"]) if r["point"] else "-",
                        num(r["point"]["error"]) if r["point"] else "-"] for f, r in use], text_cols=(0, 2))
        missing = []
        if not any(analysis.headline(ee, c.bk) for ee in a["equal_error"]):
            missing.append("backends at one error bound (runs of tiled and another backend, with errors)")
        if not any(r["sphere"] and r["spheroid"] for f in a["findings"]["bounds"] for r in f["rows"]):
            missing.append("sphere against spheroid (runs with parameters.alpha set, both bounds and stats)")
        if not any(vpl_count_sentence(f) for f in a["findings"]["vpl_count"]):
            missing.append("VPL count (runs at two or more RSM sizes at one error bound)")
        if not a["findings"]["seeds"]:
            missing.append("seeds (runs with error.seeds: plan bias_seeds > 1)")
        if missing:
            doc.absent("Missing from these results: " + "; ".join(missing) + ".")
        for n in a["notes"]:
            doc.p(f"Note: {n}.", note=True)
    return True


def section_device(doc, c):
    h2(doc, "device")
    rows = []
    for i, (path, d) in enumerate(c.files):
        dev, tool = d["device"], d["tool"]
        # A merged file (slcbench merge) may hold runs of several devices: each run has its own.
        names = sorted({r.get("device", dev).get("name", "-") for r in d["runs"]}) or [dev.get("name", "-")]
        rows.append([str(i + 1), str(path), ", ".join(names), dev.get("type", "-"), dev.get("driver", "-"),
                     dev.get("api_version", "-"), tool.get("git_commit", "-")[:12], tool.get("build_type", "-"),
                     d.get("created", "-"), str(len(d["runs"]))])
    doc.table(["#", "file", "device", "type", "driver", "Vulkan", "git commit", "build", "created", "runs"], rows,
              text_cols=range(10))
    if any(d["tool"].get("build_type") != "Release" for _, d in c.files):
        doc.p("Warning: a Debug build; its timings are not meaningful.", note=True)
    return True


def section_equal_error(doc, c):
    found = [ee for _, a, _ in c.analyses for ee in a["equal_error"]
             if ee["targets"] and any(len(r["points"]) >= 2 for r in ee["methods"])]  # a curve
    if not found:
        return False
    h2(doc, "equal-error")
    for ee in found:
        doc.h3(f"{describe(ee['problem'])}, interleave and range per method")
        name = f"equal-error-{ee['problem']['scene']}-rsm{ee['problem'].get('rsm')}.png"
        doc.figure(Img(figures.equal_error(ee, c.bk), name, "time against error"),
                   f"{describe(ee['problem'])}: measured points (dots, bars: min-max over repeats) and each "
                   f"method's Pareto staircase (the time to reach an error is that of the fastest measured point "
                   f"at or below it); dotted: the target errors.")
        doc.p("Time at a target error: the fastest measured point with error at or below it, in ms with "
              "[min-max over its repeats]; nothing interpolated.")
        doc.table(["method"] + [f"ms at RMSE <= {num(t)}" for t in ee["targets"]] + ["points", "on the staircase"],
                  [[r["label"]] + [cell(x) for x in r["at_targets"]] + [str(len(r["points"])), str(len(r["staircase"]))]
                   for r in ee["methods"]], text_cols=(0,))
        rows = [[d["method"], d["over"], d["differs_in"], num(d["error_bound"]), num(d["error"]),
                 ms_cell(d["time_ms"], analysis.point_interval(ee, d["method"], d)),
                 ms_cell(d["over_time_ms"], analysis.point_interval(ee, d["over"], d)), ratio_text(d),
                 ranking(d, "first", "second")] for d in ee["per_delta"]]
        if rows:
            doc.p("Same image, per error bound: methods that differ only in backend or bounds render the same "
                  "image at one delta, so their measured times compare directly (time of the second over time "
                  "of the first, with [min of one's repeats over max of the other's, max over min]):")
            doc.table(["method", "over", "differs in", "delta", "RMSE", "ms", "over ms", "speed-up", "ranking"],
                      rows, text_cols=(0, 1, 2, 8))
        rows = [[s["method"], s["over"], s["differs_in"], num(s["target"]), ratio_text(s),
                 ranking(s, "first", "second")]
                for s in ee["speedups"] if s["speedup"] is not None and s["differs_in"] not in analysis.SAME_IMAGE]
        if rows:
            doc.p("Different images (range, interleave), at equal error: time of the second method's fastest "
                  "measured point meeting the RMSE over the first's:")
            doc.table(["method", "over", "differs in", "RMSE at most", "speed-up", "ranking"], rows,
                      text_cols=(0, 1, 2, 5))
        if not ee["per_delta"] and not rows:
            doc.absent("No target error that two methods differing in one field both reach.")
    return True


def section_paper_bounds(doc, c):
    found = paper_findings(doc, c, "bounds", "bounds")
    if not found:
        return False
    for a, f in found:
        doc.h3(f"{describe(f['problem'])}, {f['problem']['backend']}")
        doc.p("Glossy VPLs only (stats.glossy), as the paper's table counts them; ms with [min-max over repeats].")
        rows = []
        for r in f["rows"]:
            s, e, n, p = r["sphere"] or {}, r["spheroid"] or {}, r["ellipsoid"] or {}, r["paper"] or {}
            rows.append([num(r["alpha"]), num(s.get("glossy_vpls_per_pixel")), num(s.get("glossy_fp_vpls_per_pixel")),
                         ms_cell(s.get("time_ms"), s.get("time_interval")), num(e.get("glossy_vpls_per_pixel")),
                         num(e.get("glossy_fp_vpls_per_pixel")), ms_cell(e.get("time_ms"), e.get("time_interval")),
                         times(r["sphere_over_spheroid"]), ratio_text(r["time"]),
                         exact(p.get("sphere_vpls_per_pixel")), exact(p.get("ellipsoid_vpls_per_pixel")),
                         exact(p.get("sphere_tiled_ms")), exact(p.get("ellipsoid_tiled_ms")),
                         num(n.get("glossy_vpls_per_pixel")), ms_cell(n.get("time_ms"), n.get("time_interval")),
                         times(r["spheroid_over_ellipsoid"])])
        doc.table(["alpha", "sphere VPLs/px", "sphere FP/px", "sphere ms", "spheroid VPLs/px", "spheroid FP/px",
                   "spheroid ms", "sphere/spheroid VPLs", "sphere/spheroid ms", "paper sphere", "paper ellipsoid",
                   "paper sphere ms", "paper ellipsoid ms", "narrowed ellipsoid VPLs/px", "narrowed ms",
                   "spheroid/narrowed VPLs"], rows)
        name = f"bounds-{f['problem']['scene']}.png"
        doc.figure(Img(figures.bounds(f, a["paper"]), name, "sphere against spheroid"),
                   f"{f['problem']['scene']}: VPLs/pixel (left) and tiled time (right) against alpha; dotted: the "
                   f"paper's ({a['paper']['setup']}).")
    return True


def section_paper_vpl_count(doc, c):
    found = [f for _, f in paper_findings(doc, c, "vpl_count", "vplcount")]
    if not found:
        return False
    for f in found:
        prob = f["problem"]
        doc.h3(f"{prob['scene']} ({prob.get('width')}x{prob.get('height')}), {prob['backend']}, "
               f"{prob.get('bounds')} bounds, interleave {prob.get('interleave')}")
        doc.p(f"Bias: the mean over K >= {analysis.MIN_SEEDS} seeds of each seed's mean relative bias, with its "
              f"{analysis.BIAS_INTERVAL}; '-' with fewer seeds.")
        doc.table(["range", "delta", "RSM", "VPLs", "ms", "VPLs/px", "accepted/px", "RMSE", "bias"],
                  [[r["range"], num(r["error_bound"]), str(r["rsm"]), count(r["vpls"]),
                    ms_cell(r["time_ms"], r["time_interval"]), num(r["vpls_per_pixel"]),
                    num(r["accepted_vpls_per_pixel"]), num(r["rmse"]), bias_cell(r["bias"])]
                   for r in f["at_equal_delta"]], text_cols=(0,))
        if f["at_equal_error"]:
            doc.p("At equal error (each RSM's own staircase, against its own exact reference): the fastest "
                  "measured point meeting the RMSE.")
            doc.table(["range", "RSM", "RMSE at most", "ms", "RMSE", "delta", "VPLs/px", "accepted/px", "bias"],
                      [[r["range"], str(r["rsm"]), num(r["target"]), cell(r), num(r.get("error")),
                        num(r.get("error_bound")), num(r.get("vpls_per_pixel")), num(r.get("accepted_vpls_per_pixel")),
                        bias_cell(r.get("bias"))] for r in f["at_equal_error"]], text_cols=(0,))
        doc.figure(Img(figures.vpl_count(f), f"vplcount-{prob['scene']}.png", "against VPL count"),
                   "Solid: stochastic ranges; dashed: the fixed range; colour: delta.")
    return True


def section_paper_backends(doc, c):
    found = paper_findings(doc, c, "backends", "backends")
    if not found:
        return False
    for a, f in found:
        pb = a["paper"]["backends"]
        quoted = quoted_ratios(pb)
        others = analysis.compared_backends(f)
        doc.h3(f"{describe(f['problem'])}, {analysis.method_label(f['method']).replace('tiled ', '')}: "
               f"{lobes(f['problem'])}")
        doc.p("Every backend renders the same image at one delta: measured times, ms with [min-max over "
              "repeats], ratios with [min over max, max over min].")
        doc.table(["delta", "RMSE", "tiled ms"] + [h for b in others for h in (f"{b} ms", f"{b} / tiled")] +
                  [f"paper {b} / tiled" for b in others if b in quoted],
                  [[num(r["error_bound"]), num(r["error"]), ms_cell(r["tiled_ms"], r["tiled_interval"])] +
                   [x for b in others
                    for x in (ms_cell(r[f"{b}_ms"], r[f"{b}_interval"]), ratio_text(r[f"{b}_over_tiled"]))] +
                   [span(quoted[b]) for b in others if b in quoted] for r in f["rows"]])
        if len(f["rows"]) < 2:
            continue  # one error bound: the table says it all
        name = f"backends-{f['problem']['scene']}-rsm{f['problem'].get('rsm')}.png"
        doc.figure(Img(figures.backends(f, others, quoted), name, "backends per error bound"),
                   f"Time over tiled's per error bound (bars: intervals); bands: the paper's ranges ({pb['note']}).")
    return True


def section_paper_seeds(doc, c):
    found = [f for _, f in paper_findings(doc, c, "seeds", "seeds")]
    if not found:
        return False

    def slope(f):
        if f["fixed_range"]:
            return "0 by construction (fixed range: one image for every seed)"
        iv = f["slope_interval"]
        return f"{num(f['slope'], 2)}" + (f" [{num(iv[0], 2)}, {num(iv[1], 2)}]" if iv else "")

    doc.table(["configuration", "method", "delta", "K", "RMSE of the K-seed mean", "log-log slope",
               f"bias over the seeds ({analysis.BIAS_INTERVAL})"],
              [[describe(f["problem"]), f["label"], num(f["error_bound"]), slashes(f["k"]), slashes(f["rmse"]),
                slope(f), bias_cell(f["bias"])] for f in found], text_cols=(0, 1, 5))
    doc.figure(Img(figures.seeds(found), "seeds.png", "error against seeds"),
               "Error of the mean of K seeds: an unbiased estimate falls with slope -0.5, a biased one levels off; "
               "with the fixed range every seed renders one image, so the line is flat by construction.")
    return True


def section_times(doc, c):
    timed = [r for r in c.runs if r.status != "failed" and r.get("times_ms", "backend", "median") is not None]
    if not timed:
        return False
    h2(doc, "times")
    base = backends_list.BASE
    doc.p(f"GPU time of the backend's own passes (culling + shading): the median over the repeats of each "
          f"repeat's median over its timed frames, with [min-max over the repeats]; frame: the whole frame's median; "
          f"x {base}: backend time over the {base} backend's in the same configuration, with its interval; "
          f"of ideal: a culling backend's speed-up over unculled as a share of the VPLs/px it saves "
          f"(unculled's VPLs/px over its own), 100 % when culling costs nothing beyond the VPLs it removes; "
          f"x floor: VPLs/px over the floor, the VPLs/px whose bounding volume holds the pixel's point (stats "
          f"floor_vpls_per_pixel), which no culling with these volumes goes below: the backend's culling slack; "
          f"tests/px: volume-vs-frustum culling tests per pixel where the backend counts them (tiled: both levels), "
          f"the culling work beside VPLs/px, the shading work. "
          f"Backends in the order of slcbench backends: culling ones, then unculled, then the exact reference.")
    rows = []
    # A backend's variant (its own options off their defaults) is a row of the configuration it
    # varies, named by those options ("tiled tile_test=all"), beside the backend as it comes.
    own = c.bk.option_keys()

    def variant(r):
        return " ".join([r.backend] + analysis.options_text(analysis.method_of(r.d, c.bk)["options"]))

    for scene, sruns in sorted(c.by_scene(timed).items()):
        keys = varying(sruns, drop={"frames", "warmup", "repeats", "seed"} | own)
        for cfg, cruns in sorted(group(sruns, lambda r: (r.src, r.config(own))).items()):
            per_backend = group(cruns, variant)
            med = {b: analysis.median([analysis.run_time(r.d)[0] for r in rs]) for b, rs in per_backend.items()}
            spans = {b: [analysis.run_time(r.d)[1] for r in rs] for b, rs in per_backend.items()}
            spans = {b: [min(v[0] for v in iv), max(v[1] for v in iv)] if all(iv) else None
                     for b, iv in spans.items()}
            vpls = {b: analysis.median([r.get("stats", "vpls_per_pixel") for r in rs]) for b, rs in per_backend.items()}
            floors = {b: analysis.median([r.get("stats", "floor_vpls_per_pixel") for r in rs])
                      for b, rs in per_backend.items()}
            for b in sorted(per_backend, key=lambda v: (c.bk.order(per_backend[v][0].backend), v)):
                rs = per_backend[b]
                r0 = rs[0]
                frame = analysis.median([r.get("times_ms", "frame", "median") for r in rs])
                ratio = {"speedup": med[b] / med[base], "interval": analysis.ratio_interval(spans[base], spans[b])} \
                    if med.get(base) else None
                ideal = analysis.culling_efficiency({**med, r0.backend: med[b]}, {**vpls, r0.backend: vpls[b]},
                                                    r0.backend, c.bk)
                mem = r0.get("memory_bytes", "backend")
                rows.append([scene, label(r0, keys, c.multi_file), short_backend(b, r0.status),
                             f"{fmt(med[b])} {interval_text(spans[b], fmt)}", fmt(frame), ratio_text(ratio),
                             f"{100 * ideal:.0f} %" if ideal is not None else "-", fmt(vpls[b], 2),
                             f"{fmt(vpls[b] / floors[b], 2)}x" if vpls[b] is not None and floors[b] else "-",
                             fmt(analysis.median([r.get("backend_report", "candidate_tests_per_pixel") for r in rs]), 2),
                             fmt(analysis.median([r.get("stats", "fp_vpls_per_pixel") for r in rs]), 2),
                             fmt(analysis.median([r.get("error", "indirect", "rmse") for r in rs]), 4),
                             fmt(mem / 2**20, 2) if mem is not None else "-", str(len(rs))])
    doc.table(["scene", "config", "backend", "backend ms [min-max over repeats]", "frame ms", f"x {base}", "of ideal",
               "VPLs/px", "x floor", "tests/px", "FP VPLs/px", "RMSE indirect", "backend MiB", "runs"], rows, text_cols=(0, 1, 2))
    if not any(r.backend == base for r in timed):
        doc.absent(f"x {base}: no run of the {base} backend in these results, so no time ratios.")
    bad = [r for r in c.runs if r.status != "ok"]
    if bad:
        doc.h3("Runs not ok")
        doc.table(["file", "run", "scene", "backend", "status", "error_message / backend_report"],
                  [[str(r.path), str(r.index), r.scene, r.backend, r.status,
                    (r.get("error_message") or json.dumps(r.get("backend_report") or {}, sort_keys=True))[:300]]
                   for r in bad], text_cols=range(6))
    return True


def section_images(doc, c):
    sel = [r for r in c.runs if r.status != "failed" and r.get("images")]
    if not sel:
        return False
    h2(doc, "images")
    doc.p(f"Indirect light tone-mapped with Reinhard's operator c/(1+c) per channel after an exposure that maps "
          f"the exact reference's log-average luminance to {KEY}, then gamma 1/{GAMMA}; the same exposure for every "
          f"image of a grid. Error: max over RGB of |indirect - reference| (inferno, 0 to the grid's 99th percentile). "
          f"VPLs/pixel: brightness = VPLs accepted (counts B), colour = false positives (counts G, white none, "
          f"yellow-red-magenta many), black = no VPL tested.")
    grids, seen = [], set()
    for (scene, src, cfg), g in sorted(group(sel, lambda r: (r.scene, r.src, r.config(("frames", "warmup",
                                                                                          "repeats")))).items()):
        per_backend = {}
        for r in g:
            per_backend.setdefault(r.backend, r)
        paths = tuple(sorted(str(v) for r in per_backend.values() for v in (r.get("images") or {}).values()))
        if paths in seen:
            continue
        seen.add(paths)
        grids.append((scene, g, per_backend))
    if len(grids) > MAX_GRIDS:
        doc.p(f"{len(grids) - MAX_GRIDS} further image grids left out (at most {MAX_GRIDS}).", note=True)
    for n, (scene, g, per_backend) in enumerate(grids[:MAX_GRIDS]):
        keys = varying([r for r in sel if r.scene == scene], drop=("frames", "warmup", "repeats"))
        backends = c.bk.sort(per_backend)
        ref_run = next((r for r in per_backend.values() if r.get("images", "reference_indirect")), None)
        ref = read_exr(ref_run, "reference_indirect") if ref_run else None
        indirect = {b: read_exr(per_backend[b], "indirect") for b in backends}
        errors = {b: read_exr(per_backend[b], "error") for b in backends}
        counts = {b: read_exr(per_backend[b], "counts") for b in backends}
        base = ref if ref is not None else next((i for i in indirect.values() if i is not None), None)
        exposure = exposure_for(base) if base is not None else 1.0
        err_scale = robust_max([e.max(axis=-1) for b, e in errors.items() if e is not None and
                                c.bk.kind(b) != "exact"] or [e.max(axis=-1) for e in errors.values() if e is not None])
        acc_scale = robust_max([x[..., 2] for x in counts.values() if x is not None])
        fp_scale = robust_max([x[..., 1] for x in counts.values() if x is not None])
        shape = base.shape if base is not None else (1, 1)
        width = shape[1] * max(1, min(4, round(192 / max(shape[1], 1))))
        stem = f"img{n}-{scene}"

        def image(img, kind, b, caption):
            if img is None:
                return "-"
            return Img(png_bytes(img), f"{stem}-{b}-{kind}.png", caption, width)

        header = ["", "exact reference"] + [short_backend(b, per_backend[b].status) for b in backends]
        rows = [["indirect", image(tone_map(ref, exposure), "indirect", "exact-reference", "exact reference indirect")
                 if ref is not None else "-"] +
                [image(tone_map(indirect[b], exposure) if indirect[b] is not None else None, "indirect", b,
                       f"{b} indirect") for b in backends]]
        if any(e is not None for e in errors.values()):
            rows.append(["error", ""] + [image(error_png(errors[b], err_scale) if errors[b] is not None else None,
                                               "error", b, f"{b} error") for b in backends])
        if any(x is not None for x in counts.values()):
            rows.append(["VPLs/pixel", ""] + [image(counts_png(counts[b], acc_scale, fp_scale) if counts[b] is not None
                                                    else None, "counts", b, f"{b} VPLs/pixel") for b in backends])
        doc.h3(f"{scene}: {label(g[0], keys, c.multi_file)}")
        doc.table(header, rows, cls="grid", text_cols=(0,))
        doc.p(f"Scales: error 0 to {err_scale:.3g} (radiance); accepted VPLs 0 to {acc_scale:.3g}; false positives "
              f"0 to {fp_scale:.3g} per pixel.", note=True)
    return True


def section_frames(doc, c):
    sel = [r for r in c.runs if len(r.get("frame_times_ms") or []) >= 2]  # one frame is no line
    if not sel:
        return False
    h2(doc, "frames")
    for scene, sruns in sorted(c.by_scene(sel).items()):
        keys = varying(sruns, drop=("seed",))
        shown = c.shown(sruns)
        lines = []
        for r in shown:
            lab = label(r, keys, c.multi_file)
            lines.append((r.backend + (f" {lab}" if lab != "default" else ""), r.get("frame_times_ms")))
        extra = f" ({len(sruns) - len(shown)} more runs left out)" if len(sruns) > len(shown) else ""
        doc.figure(Img(figures.frames(scene, lines), f"frames-{scene}.png", f"per-frame times, {scene}"),
                   f"{scene}: GPU time of each timed frame (frame_times_ms){extra}.")
    return True


def section_temporal(doc, c):
    sel = [r for r in c.runs if isinstance(r.get("temporal"), dict)
           and (r.get("temporal", "flicker") or r.get("temporal", "running_mean_rmse"))]
    if not sel:
        return False
    h2(doc, "temporal")
    for scene, sruns in sorted(c.by_scene(sel).items()):
        keys = varying(sruns, drop=("seed",))
        lines = [(r.backend + (f" {label(r, keys, c.multi_file)}" if keys or c.multi_file else ""),
                  r.get("temporal", "flicker") or [], r.get("temporal", "running_mean_rmse") or [])
                 for r in c.shown(sruns)]
        doc.figure(Img(figures.temporal(scene, lines), f"temporal-{scene}.png", f"temporal stability, {scene}"),
                   f"{scene}: frame-to-frame relative difference (left) and running-mean RMSE (right).")
    return True


# (anchor, section, the data it needs: named in the closing line when a file has none)
SECTIONS = [
    ("findings", section_findings, None),
    ("device", section_device, None),
    ("equal-error", section_equal_error, "runs with errors at two or more error bounds"),
    ("bounds", section_paper_bounds, "runs with parameters.alpha set, both bounds and stats"),
    ("vplcount", section_paper_vpl_count, "runs at two or more RSM sizes in one configuration"),
    ("backends", section_paper_backends, "runs of tiled and another culling backend at one error bound"),
    ("seeds", section_paper_seeds, "runs with error.seeds: plan bias_seeds > 1"),
    ("times", section_times, "runs with times_ms"),
    ("images", section_images, "runs with images: slcbench --images"),
    ("frames", section_frames, "runs with two or more frame_times_ms"),
    ("temporal", section_temporal, "runs with temporal.flicker or temporal.running_mean_rmse"),
]


def build(files, folder):
    """The report of FILES (results.load_checked), written into FOLDER (report.html, report.md, PNGs)."""
    c = Context(files)
    doc = Doc(folder)
    doc.h1("slcbench report")
    doc.p(f"{len(c.runs)} runs from {len(c.files)} results file(s). Times in ms (GPU timestamps), memory in MiB; "
          f"definitions in results/README.md.")
    omitted = [f"{TITLES[anchor]} ({needs})" for anchor, section, needs in SECTIONS if not section(doc, c)]
    if omitted:
        doc.p("Not in this file: " + "; ".join(omitted) + ".", note=True)
    doc.write("slcbench report")
