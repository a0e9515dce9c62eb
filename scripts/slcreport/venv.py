"""The entry points' first call: run the calling script under the project's venv (scripts/setup
makes it; numpy, matplotlib, OpenEXR and jsonschema are there)."""
import os
import sys
from pathlib import Path

from . import VENV


def use_venv():
    """Re-executes the running script under the venv's Python, whatever started it (once: the
    environment variable stops a loop). Only an entry point calls this: a library import never
    replaces the process it is imported into."""
    python = VENV / "bin" / "python"
    if Path(sys.prefix).resolve() != VENV.resolve() and python.exists() and not os.environ.get("SLC_REPORT_NO_REEXEC"):
        os.environ["SLC_REPORT_NO_REEXEC"] = "1"
        os.execv(str(python), [str(python), str(Path(sys.argv[0]).resolve()), *sys.argv[1:]])
