"""Reading slcbench results files, validated against results/schema.json."""
import json
from pathlib import Path

from . import ROOT

SCHEMA = ROOT / "results" / "schema.json"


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


def is_added_field(error):
    """Is ERROR a field that results/schema.json requires and the file lacks, of the kinds a later
    version adds: a run parameter (every run records every parameter) or a stats count (runs[].stats,
    frames[].stats, their lobes)."""
    path = list(error.absolute_path)
    return (error.validator == "required" and len(path) >= 3 and path[0] == "runs"
            and (path[2:] == ["parameters"] or "stats" in path[2:]))


def load_results(path, validator=None, older=False):
    """The results file at PATH, validated against results/schema.json. OLDER: a file written before
    some run parameters or stats counts were recorded (a baseline) is accepted without them."""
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
    error = jsonschema.exceptions.best_match(e for e in errors if not (older and is_added_field(e)))
    if error is not None:
        raise ResultsError(f"{path}: {field_path(error.absolute_path)}: {error.message} (results/schema.json)")
    return doc


def get(d, *keys):
    for k in keys:
        if not isinstance(d, dict) or k not in d:
            return None
        d = d[k]
    return d


class Run:
    """A run record with where it came from."""

    def __init__(self, doc, src, path, index):
        self.d, self.src, self.path, self.index = doc, src, path, index
        self.scene, self.backend, self.status = doc["scene"], doc["backend"], doc["status"]
        self.params = doc.get("parameters", {})

    def field(self, *keys):
        return f"runs[{self.index}]" + "".join(f".{k}" for k in keys)

    def get(self, *keys):
        return get(self.d, *keys)

    def config(self, drop=()):
        return json.dumps({k: v for k, v in self.params.items() if k not in drop}, sort_keys=True)


def resolve_image(run, kind):
    """Path of image KIND of RUN, or None when the run has none. Relative paths: against the results
    file's folder, the working directory, then the repository root."""
    rel = run.get("images", kind)
    if rel is None:
        return None
    p = Path(rel)
    candidates = [p] if p.is_absolute() else [Path(run.path).parent / p, Path.cwd() / p, ROOT / p]
    for c in candidates:
        if c.is_file():
            return c
    raise ResultsError(f"{run.path}: {run.field('images', kind)}: {rel}: no such image file")


def load_checked(paths):
    """The results files PATHS as (path, document) pairs, each valid and with every image it names
    found: bad input ends here, before the report imports its drawing (matplotlib: 1.4 s)."""
    validator = make_validator()
    files = [(p, load_results(p, validator)) for p in paths]
    for i, (p, d) in enumerate(files):
        for j, r in enumerate(d["runs"]):
            run = Run(r, i, p, j)
            for kind in run.get("images") or {}:
                resolve_image(run, kind)
    return files
