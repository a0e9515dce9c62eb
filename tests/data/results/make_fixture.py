#!/usr/bin/env python3
"""Writes fixture.json and images/*.exr beside this file: a small, realistic slcbench results file
(the shape harness/bench/run.cpp writes) for tests/test_report.py. Deterministic; rerun after a schema
change:  .venv/bin/python tests/data/results/make_fixture.py"""
import json
from pathlib import Path

import numpy as np
import OpenEXR

HERE = Path(__file__).resolve().parent
W, H = 16, 12
rng = np.random.default_rng(8)

FRONT = ["gbuffer", "rsm", "vpl_generate", "vpl_bounds", "interleave", "direct"]
OWN = {"reference": ["reference"], "unculled": ["unculled"], "tiled": ["tiled_depth", "tiled_cull", "tiled_shade"],
       "splatting": ["splat"], "clustered": ["cluster_raster", "cluster_lists", "cluster_shade"]}
SPEED = {"reference": 1.0, "unculled": 0.7, "tiled": 0.25, "splatting": 0.6, "clustered": 0.35}


def stats3(v):
    return {"median": round(v, 6), "min": round(v * 0.95, 6), "max": round(v * 1.1, 6)}


def repeated(v, spread=(0.96, 1.0, 1.05)):
    """Backend or frame times of 3 repeats whose medians are V times SPREAD (round 0 first: V)."""
    reps = [round(v * f, 6) for f in (spread[1], spread[0], spread[2])]
    return {"median": reps[0], "min": round(v * 0.95, 6), "max": round(v * 1.1, 6), "repeats": reps,
            "interval": [min(reps), max(reps)]}


def write_exr(name, rgb):
    (HERE / "images").mkdir(exist_ok=True)
    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}
    with OpenEXR.File(header, {"RGB": np.ascontiguousarray(rgb, dtype=np.float32)}) as f:
        f.write(str(HERE / "images" / name))
    return f"images/{name}"


def run(scene, backend, *, rsm=32, error_bound=5e-4, alpha=None, bounds="ellipsoid", rng_kind="stochastic",
        images=None, status="ok", report=None, plan=None, temporal=None, stats=True, interleave=8):
    glossy = scene == "glossy-ring"
    vpls = int(rsm * rsm * (1.2 if glossy else 0.61))
    base = SPEED[backend] * vpls / 600 * (0.5 / error_bound) ** (0.3 if backend != "reference" else 0)
    if rng_kind == "fixed" and backend not in ("reference", "unculled"):
        base *= 0.8
    frames = [round(base * (1 + 0.05 * x) + 1.3, 6) for x in rng.standard_normal(3)]
    passes = FRONT + OWN[backend] + ["resolve"]
    times = {p: stats3(0.1) for p in FRONT + ["resolve"]}
    for p in OWN[backend]:
        times[p] = stats3(base / len(OWN[backend]))
    times["frame"] = {"median": sorted(frames)[1], "min": min(frames), "max": max(frames)}
    times["frame"].update(repeats=[times["frame"]["median"]] * 3, interval=[times["frame"]["median"]] * 2)
    times["backend"] = repeated(base)
    culled = backend not in ("reference", "unculled")
    rmse = 0.03 if not culled else 0.03 + 40 * error_bound * (2 if rng_kind == "fixed" else 1)
    err = lambda k: {"rmse": rmse * k, "rel_mse": rmse * 1.5 * k, "mean_rel_bias": (-0.2 if rng_kind == "fixed" else 0.004) * k,
                     "max_abs": rmse * 30 * k}
    r = {
        "scene": scene, "scene_path": f"/work/main/scenes/{scene}.json", "backend": backend, "status": status,
        "parameters": {"width": W, "height": H, "rsm": rsm, "interleave": interleave, "error_bound": error_bound,
                       "dmin": 0.01, "seed": 1, "range": rng_kind, "bounds": bounds, "frames": 3, "warmup": 1,
                       "repeats": 3,
                       "alpha": alpha, "effects": ["direct", "diffuse", "glossy"] if glossy else ["direct", "diffuse"],
                       "tile": 16, "cluster_tile": 16, "cluster_slices": 16,
                       "conservative": "auto", "list_bits": "auto", "tile_units": "sub-image pixels"},
        "passes": passes, "times_ms": times, "frame_times_ms": frames,
        "vpls": {"generated": vpls, "diffuse": vpls // 2 if glossy else vpls, "glossy": vpls - vpls // 2 if glossy else 0,
                 "texels_dropped": rsm * rsm - vpls // (2 if glossy else 1), "slots": rsm * rsm * (2 if glossy else 1)},
        "memory_bytes": {"frontend": 1162944, "backend": {"reference": 0, "unculled": 0}.get(backend, 65536 * rsm)},
        "backend_report": report or {},
        "error": {"indirect": err(1.0), "final": err(0.6), "indirect_vs_interleaved_reference": err(0.3 if culled else 0.0)},
        "images": images or {},
    }
    if stats:
        a = 0.4 if alpha is None else alpha
        vpp = (40.0 * (0.4 / a) ** 0.5 if bounds == "sphere" else 14.0) * rsm / 32 if culled else float(vpls) * 0.016
        fp = 0.0 if backend == "reference" else 0.6
        share = 0.7 if glossy else 0.0  # of the VPLs per pixel, the glossy lobe's
        floor = 8.0 * rsm / 32  # of the configuration: the same for every backend
        lobe = lambda f: {"vpls_per_pixel": vpp * f, "fp_vpls_per_pixel": vpp * f * fp, "floor_vpls_per_pixel": floor * f}
        r["stats"] = {"vpls_per_pixel": vpp, "fp_vpls_per_pixel": vpp * fp, "floor_vpls_per_pixel": floor,
                      "covered_pixels": 180,
                      "diffuse": lobe(1 - share), "glossy": lobe(share)}
    if plan:
        r["plan"] = plan
        r["config_id"] = plan["config_id"]
    if temporal:
        r["temporal"] = temporal
    return r


seed_rng = np.random.default_rng(24)  # apart from rng, so that the other values stay as they were


def seed_biases(kind, fixed_bias):
    """Each of 8 seeds' mean_rel_bias: noise around 0 with stochastic ranges; with the fixed range
    every seed renders one image, so one value 8 times."""
    if kind == "fixed":
        return [fixed_bias] * 8
    return [round(float(x), 6) for x in seed_rng.normal(0.0, 0.01, 8)]


def main():
    runs = []
    # cornell-box, default configuration: every backend, with images.
    y, x = np.mgrid[0:H, 0:W]
    ref = np.stack([0.5 + 0.4 * (x < 4), 0.5 + 0.0 * x, 0.5 + 0.4 * (x >= 12)], -1) * (0.3 + y[..., None] / H)
    ref[0, :] = 0  # a row without light
    ref_path = write_exr("cornell-box_reference_exact_indirect.exr", ref)
    for b in ["reference", "unculled", "tiled", "splatting", "clustered"]:
        noise = 0.02 if b in ("reference", "unculled") else 0.1
        img = ref * (1 + noise * rng.standard_normal(ref.shape))
        tested = rng.integers(5, 40, (H, W)).astype(np.float32)
        fp = np.zeros_like(tested) if b == "reference" else np.floor(tested * rng.uniform(0, 0.7, (H, W)))
        counts = np.stack([tested, fp, tested - fp], -1)
        counts[0, :] = 0
        images = {"indirect": write_exr(f"cornell-box_{b}_indirect.exr", img),
                  "error": write_exr(f"cornell-box_{b}_error.exr", np.abs(img - ref)),
                  "counts": write_exr(f"cornell-box_{b}_counts.exr", counts),
                  "reference_indirect": ref_path}
        temporal = None
        if b == "tiled":
            temporal = {"flicker": [None, 0.12, 0.11, 0.13, 0.12],
                        "running_mean_rmse": [0.05, 0.036, 0.03, 0.026, 0.023]}
        runs.append(run("cornell-box", b, images=images, temporal=temporal))
    # glossy-ring: VPLs/pixel, sphere against spheroid bounds per roughness (tiled), and the narrowed
    # ellipsoid at 0.1, with 15 % fewer.
    for alpha in [0.4, 0.2, 0.1, 0.05]:
        for bounds in ["sphere", "spheroid"] + (["ellipsoid"] if alpha == 0.1 else []):
            r = run("glossy-ring", "tiled", alpha=alpha, bounds=bounds,
                    plan={"config_id": f"alpha-{alpha}-{bounds}", "repeat": 0})
            st = r["stats"]  # per-lobe stats: the glossy VPLs are 3/4 of the tested ones
            if bounds == "ellipsoid":
                st["vpls_per_pixel"] *= 0.85
                st["fp_vpls_per_pixel"] *= 0.85
            for lobe, share in (("glossy", 0.75), ("diffuse", 0.25)):
                st[lobe] = {"vpls_per_pixel": st["vpls_per_pixel"] * share,
                            "fp_vpls_per_pixel": st["fp_vpls_per_pixel"] * share,
                            "floor_vpls_per_pixel": st["floor_vpls_per_pixel"] * share}
            runs.append(r)
    # glossy-ring: time against error across error bounds.
    for b in ["tiled", "splatting", "clustered"]:
        for delta in [1e-4, 5e-4, 2e-3]:
            runs.append(run("glossy-ring", b, error_bound=delta, report={"batch": 512} if b == "clustered" else {},
                            plan={"config_id": f"delta-{delta}", "repeat": 0}))
    # glossy-ring at RSM 24: time at equal error with known answers. Every method has the same
    # error at a delta (culled images equal the unculled estimate's); times fall as delta grows,
    # tiled's like 0.64 / rmse ms: at RMSE 0.005 it needs 128 ms, splatting 2.4x and clustered
    # 21x that. Interleave 1 goes below interleave 8's floor (0.004); the fixed range levels off.
    curves = {("tiled", 8, "stochastic"): ([0.064, 0.016, 0.004], [10, 40, 160]),
              ("splatting", 8, "stochastic"): ([0.064, 0.016, 0.004], [24, 96, 384]),
              ("clustered", 8, "stochastic"): ([0.064, 0.016, 0.004], [210, 840, 3360]),
              ("unculled", 8, "stochastic"): ([0.064, 0.016, 0.004], [300, 310, 320]),
              ("tiled", 8, "fixed"): ([0.07, 0.03, 0.025], [8, 30, 120]),
              ("tiled", 1, "stochastic"): ([0.016, 0.004, 0.001], [200, 400, 800])}
    for (b, n, kind), (errors, ms) in curves.items():
        for delta, e, t in zip([4e-3, 1e-3, 2.5e-4], errors, ms):
            r = run("glossy-ring", b, rsm=24, error_bound=delta, interleave=n, rng_kind=kind)
            r["error"]["indirect"]["rmse"] = e
            r["times_ms"]["backend"] = repeated(float(t), (0.93, 1.0, 1.06))
            runs.append(r)
    # Seeds: the K-seed mean's error falls like K^-1/2 with stochastic ranges, not with the fixed one.
    for kind in ["stochastic", "fixed"]:
        r = run("glossy-ring", "tiled", rsm=20, error_bound=2e-3, interleave=1, rng_kind=kind)
        r["parameters"]["seeds"] = 8
        r["error"]["seeds"] = [{"k": k, "rmse": 0.02 * (k ** -0.5 if kind == "stochastic" else 1.0),
                                "rel_mse": 0.01, "mean_rel_bias": 0.0, "max_abs": 0.1} for k in (1, 2, 4, 8)]
        r["error"]["seed_bias"] = seed_biases(kind, 0.0)
        runs.append(r)
    # A sweep record of a configuration that could not be rendered.
    runs.append({"scene": "glossy-ring", "backend": "clustered", "status": "failed", "config_id": "delta-1e-05",
                 "error_message": "clustered: 2088960 clusters x 2048 VPLs exceed the device's maxStorageBufferRange (2048 MiB)"})
    # cornell-box: time against VPL count, stochastic and fixed ranges (no counts from splatting here).
    for b in ["tiled", "splatting"]:
        for kind in ["stochastic", "fixed"]:
            for rsm in [16, 64]:
                r = run("cornell-box", b, rsm=rsm, rng_kind=kind, stats=b != "splatting")
                r["parameters"]["seeds"] = 8
                r["error"]["seed_bias"] = seed_biases(kind, -0.05 * rsm / 16)
                runs.append(r)
    doc = {"schema_version": 1,
           "tool": {"name": "slcbench", "git_commit": "4b7aec661ecb27e3d01d90528f99dcb8d9224956", "build_type": "Release"},
           "created": "2026-12-14T06:51:34Z",
           "device": {"name": "llvmpipe (LLVM 15.0.6, 256 bits)", "type": "cpu",
                      "driver": "llvmpipe Mesa 22.3.6 (LLVM 15.0.6)", "api_version": "1.3.230", "index": 0,
                      "timestamps": True, "geometry_shader": True, "conservative_rasterization": False,
                      "shared_memory_bytes": 32768, "subgroup_size": 8, "subgroup_ballot": True,
                      "max_storage_buffer_range": 134217728,
                      "device_local_bytes": 2147483648},
           "runs": runs}
    (HERE / "fixture.json").write_text(json.dumps(doc, indent=1) + "\n")


if __name__ == "__main__":
    main()
