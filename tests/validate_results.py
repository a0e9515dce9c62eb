#!/usr/bin/env python3
"""Validates a results file against the schema and checks that every image it names exists.
  validate_results.py RESULTS SCHEMA     exit 0: valid; 1: not (one message naming file and field)"""
import json
import sys
from pathlib import Path

import jsonschema


def main(results, schema):
    try:
        doc = json.loads(Path(results).read_text())
    except (OSError, json.JSONDecodeError) as e:
        print(f"validate_results: {results}: {e}", file=sys.stderr)
        return 1
    validator = jsonschema.Draft202012Validator(json.loads(Path(schema).read_text()))
    errors = sorted(validator.iter_errors(doc), key=lambda e: list(map(str, e.absolute_path)))
    for e in errors:
        where = "".join(f"[{k}]" if isinstance(k, int) else f".{k}" for k in e.absolute_path).lstrip(".")
        print(f"validate_results: {results}: {where or '(top level)'}: {e.message}", file=sys.stderr)
    if errors:
        return 1
    missing = 0
    for i, run in enumerate(doc["runs"]):
        for kind, path in run.get("images", {}).items():
            p = Path(path) if Path(path).is_absolute() else Path(results).parent / path
            if not p.is_file():
                print(f"validate_results: {results}: runs[{i}].images.{kind}: {path}: no such file", file=sys.stderr)
                missing += 1
    if missing:
        return 1
    print(f"validate_results: {results}: valid ({len(doc['runs'])} runs, backends "
          f"{sorted({r['backend'] for r in doc['runs']})})")
    return 0


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    sys.exit(main(sys.argv[1], sys.argv[2]))
