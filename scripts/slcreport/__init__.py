"""slcbench's results as a package: reading and validating results files (results), the one list of
backends (backends), the equal-error analysis and everything else that computes (analysis), and the
report built from them: images (EXR reading, tone mapping, PNG), figures (matplotlib), document (one
document written as HTML and Markdown), prose (numbers and sentences) and sections. Importing any of
them runs nothing: the entry points (scripts/report, analyze, compare, export-csv, perf-check) call
venv.use_venv() themselves."""
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent.parent
VENV = ROOT / ".venv"
