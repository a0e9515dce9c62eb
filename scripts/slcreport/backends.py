"""The one list of backends every script uses, from the binary: `slcbench backends --json` gives each
backend in registry order with its kind and its own parameters, so a new backend needs no edit here.

Where the list comes from, first found:
  1. the binary: $SLCBENCH when set (empty: none), else build/slcbench;
  2. backends.json beside this file, the binary's list as committed (tests/test_cli.py checks that the two
     agree), for a results file read where no binary is built (another machine);
then every backend that a results file names and the list lacks (a newer binary's) is added, in the
file's order, as a culling backend without parameters of its own.

Kinds: "exact" (the exact reference: every VPL, no stochastic range), "unculled" (every VPL through
the acceptance test: the estimate with nothing culled), "culling" (the same estimate, VPLs culled
first). Every table and figure shows backends culling ones first, then unculled, then exact, each in
registry order."""
import json
import os
import subprocess
from pathlib import Path

from . import ROOT

BINARY = ROOT / "build" / "slcbench"
SNAPSHOT = Path(__file__).resolve().parent / "backends.json"
KIND_RANK = {"culling": 0, "unculled": 1, "exact": 2}
# The paper's own method: its ratios (analysis.PAPER["backends"]) and the report's "x tiled" are
# relative to it.
BASE = "tiled"

_cache = {}


def from_binary(binary):
    """The binary's list, or None where it cannot give one (absent, or a build older than the subcommand)."""
    if binary not in _cache:
        try:
            r = subprocess.run([str(binary), "backends", "--json"], capture_output=True, text=True, timeout=60)
            _cache[binary] = json.loads(r.stdout) if r.returncode == 0 else None
        except (OSError, subprocess.SubprocessError, json.JSONDecodeError):
            _cache[binary] = None
    return _cache[binary]


def binary_path():
    given = os.environ.get("SLCBENCH")
    if given is not None:
        return Path(given) if given else None
    return BINARY if BINARY.is_file() else None


class Backends:
    """The backends: name -> {name, kind, parameters}, in registry order."""

    def __init__(self, entries, source):
        self.entries, self.source = list(entries), source
        self.by_name = {e["name"]: e for e in self.entries}
        self.index = {e["name"]: i for i, e in enumerate(self.entries)}

    def kind(self, name):
        return self.by_name[name]["kind"] if name in self.by_name else "culling"

    def culls(self, name):
        return self.kind(name) == "culling"

    def of_kind(self, kind):
        return [e["name"] for e in self.ordered() if e["kind"] == kind]

    def unculled(self):
        """The backend whose estimate nothing culls (the base of "of ideal"), or None."""
        return next(iter(self.of_kind("unculled")), None)

    def order(self, name):
        """Sort key: culling backends first, then unculled, then exact, each in registry order."""
        return (KIND_RANK.get(self.kind(name), len(KIND_RANK)), self.index.get(name, len(self.index)), name)

    def ordered(self):
        return sorted(self.entries, key=lambda e: self.order(e["name"]))

    def sort(self, names):
        return sorted(names, key=self.order)

    def parameter_keys(self):
        """Every backend's own parameters: they change a method's time and counts, not its image."""
        return {k for e in self.entries for k in e["parameters"]}

    def option_keys(self):
        """Every backend's own parameters recorded as given, with a default (not a resolved tile side)."""
        return {k for e in self.entries for k in e.get("defaults", {})}

    def defaults(self, name):
        """NAME's own parameters recorded as given (not resolved), with their defaults: {} for a backend
        the list lacks (a newer binary's)."""
        return self.by_name.get(name, {}).get("defaults", {})

    def tile_key(self, name):
        """The parameter holding NAME's tile side (its own `tile` or `*_tile`), or None."""
        keys = self.by_name.get(name, {}).get("parameters", [])
        return next((k for k in keys if k == "tile" or k.endswith("_tile")), None)

    def colour(self, name):
        """A matplotlib colour per backend, by its place in the order."""
        return f"C{sorted(self.index, key=self.order).index(name) % 10}" if name in self.index else "C9"


def load(docs=()):
    """The backends (see the module's comment), with those the results DOCS name added."""
    binary = binary_path()
    entries = from_binary(binary) if binary else None
    source = str(binary)
    if entries is None:
        entries, source = json.loads(SNAPSHOT.read_text()), str(SNAPSHOT)
    out = Backends(entries, source)
    for d in docs:
        for r in d.get("runs", []):
            name = r.get("backend")
            if name is not None and name not in out.by_name:
                out = Backends(out.entries + [{"name": name, "kind": "culling", "parameters": []}], out.source)
    return out
