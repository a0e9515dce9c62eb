"""The report's images: EXR files read, indirect light tone-mapped (Reinhard's operator and display
gamma: results/README.md, "Images in the report"), error and VPL counts in colour, PNG bytes."""
import io
import math
from pathlib import Path

import numpy as np
import OpenEXR
from matplotlib import colormaps
from matplotlib.colors import LinearSegmentedColormap
from PIL import Image

from . import ROOT
from .results import ResultsError, resolve_image

KEY = 0.18  # Reinhard key value: the exposure maps the log-average luminance to this
GAMMA = 2.2
ERROR_CMAP = colormaps["inferno"]
# False positives: white (none) through yellow and orange to red and magenta (many).
FP_CMAP = LinearSegmentedColormap.from_list("fp", ["#ffffff", "#ffe14d", "#ff8c1a", "#e8141c", "#b0108f"])


_exr_cache = {}


def read_exr(run, kind):
    """Image KIND of RUN as an H x W x 3 float array (R, G, B), None when the run has none."""
    path = resolve_image(run, kind)
    if path is None:
        return None
    if path not in _exr_cache:
        try:
            with OpenEXR.File(str(path), separate_channels=True) as f:
                ch = f.channels()
                missing = [c for c in "RGB" if c not in ch]
                if missing:
                    raise ResultsError(f"{run.path}: {run.field('images', kind)}: {path}: no channel {missing[0]}")
                _exr_cache[path] = np.stack([np.asarray(ch[c].pixels, dtype=np.float64) for c in "RGB"], axis=-1)
        except ResultsError:
            raise
        except Exception as e:
            raise ResultsError(f"{run.path}: {run.field('images', kind)}: {path}: cannot read the image: {e}")
    return _exr_cache[path]


def tone_map(rgb, exposure):
    """Reinhard c / (1 + c) per channel after EXPOSURE, then gamma 1/2.2; NaN and negatives as 0."""
    c = np.nan_to_num(rgb, nan=0.0, posinf=0.0, neginf=0.0).clip(min=0) * exposure
    return (c / (1 + c)) ** (1 / GAMMA)


def exposure_for(rgb):
    """KEY / log-average luminance over the pixels with light (Reinhard 2002)."""
    lum = 0.2126 * rgb[..., 0] + 0.7152 * rgb[..., 1] + 0.0722 * rgb[..., 2]
    lum = lum[np.isfinite(lum) & (lum > 0)]
    if lum.size == 0:
        return 1.0
    return KEY / math.exp(float(np.mean(np.log(lum + 1e-9))))


def robust_max(arrays):
    """99th percentile of the positive values of ARRAYS (a shared colour scale), at least 1e-12."""
    vals = [a[np.isfinite(a) & (a > 0)] for a in arrays if a is not None]
    vals = np.concatenate(vals) if vals else np.zeros(0)
    return max(float(np.percentile(vals, 99)), 1e-12) if vals.size else 1.0


def error_png(err, scale):
    e = np.nan_to_num(err.max(axis=-1), nan=0.0) / scale
    return ERROR_CMAP(e.clip(0, 1))[..., :3]


def counts_png(counts, acc_scale, fp_scale):
    """Brightness: accepted VPLs (B); colour: false positives (G); black: nothing tested (R = 0)."""
    tested, fp, acc = counts[..., 0], counts[..., 1], counts[..., 2]
    brightness = np.where(tested > 0, 0.2 + 0.8 * (acc / acc_scale).clip(0, 1), 0.0)
    colour = FP_CMAP((fp / fp_scale).clip(0, 1))[..., :3]
    return colour * brightness[..., None]


def png_bytes(rgb01):
    a = (np.asarray(rgb01).clip(0, 1) * 255 + 0.5).astype(np.uint8)
    buf = io.BytesIO()
    Image.fromarray(a, "RGB").save(buf, format="PNG", optimize=True)
    return buf.getvalue()
