#!/usr/bin/env python3
"""The results schema agrees with the parameter table (`slcbench parameters`): every parameter is a
property of a run's "parameters" (the resolution as width and height) and nothing else is, with
the same accepted values: enums equal the choices, flags are booleans, bounds equal the table's
(a parameter whose default the backend resolves, like tile 0, records values >= 1). With RESULTS,
also every run there records exactly the table's parameters.
  check_parameters.py SLCBENCH SCHEMA [RESULTS]     exit 0: they agree; 1: not (each difference named)"""
import json
import subprocess
import sys
from pathlib import Path

RECORD_ONLY = {"tile_units"}  # a constant of the record, not a parameter


def main(slcbench, schema_path, results=None):
    table = json.loads(subprocess.run([slcbench, "parameters"], check=True, capture_output=True, text=True).stdout)
    props = json.loads(Path(schema_path).read_text())["$defs"]["run"]["properties"]["parameters"]["properties"]
    problems = []
    keys = set()
    for row in table:
        names = ["width", "height"] if row["kind"] == "resolution" else [row["key"]]
        keys.update(names)
        for name in names:
            prop = props.get(name)
            if prop is None:
                problems.append(f"{name}: a parameter ({row['flag']}) missing from the schema")
                continue
            types = prop.get("type", [])
            types = types if isinstance(types, list) else [types]
            if row["kind"] == "text" and prop.get("enum") != row["choices"]:
                problems.append(f"{name}: schema enum {prop.get('enum')}, table choices {row['choices']}")
            if row["kind"] == "flag" and types != ["boolean"]:
                problems.append(f"{name}: a flag, schema type {types}")
            if row["kind"] in ("integer", "number", "resolution"):
                want = "number" if row["kind"] == "number" else "integer"
                if want not in types:
                    problems.append(f"{name}: schema type {types}, table {want}")
                for bound in ("maximum", "exclusive_minimum", "minimum"):
                    key = {"exclusive_minimum": "exclusiveMinimum"}.get(bound, bound)
                    if bound == "minimum" and row.get("resolved"):
                        ok = prop.get(key, float("-inf")) >= row.get(bound, float("-inf"))
                    else:
                        ok = prop.get(key) == row.get(bound)
                    if not ok:
                        problems.append(f"{name}: schema {key} {prop.get(key)}, table {row.get(bound)}")
    for name in sorted(set(props) - keys - RECORD_ONLY):
        problems.append(f"{name}: in the schema's parameters but not a parameter of the table")
    if results:
        for i, run in enumerate(json.loads(Path(results).read_text())["runs"]):
            recorded = set(run.get("parameters", {})) - RECORD_ONLY
            if recorded != keys:
                problems.append(f"{results}: runs[{i}]: records {sorted(recorded ^ keys)} unlike the table")
    for p in problems:
        print(f"check_parameters: {schema_path}: parameters.{p}", file=sys.stderr)
    if not problems:
        print(f"check_parameters: {len(table)} parameters, schema agrees")
    return 1 if problems else 0


if __name__ == "__main__":
    if len(sys.argv) not in (3, 4):
        sys.exit(__doc__)
    sys.exit(main(*sys.argv[1:]))
