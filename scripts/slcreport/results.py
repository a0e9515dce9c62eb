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
