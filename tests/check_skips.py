"""A test may skip only where what it needs is absent; any other skip fails CI.
   tests/check_skips.py CTEST_JUNIT.xml
Reads ctest's --output-junit file and checks every skipped test against its prerequisite:
the asset tests need the asset folder ($SLC_ASSETS, else ../shared/assets: tests/assets.h),
slurm_sweep needs slurm-wlm and munge (tests/test_slurm.sh), report_browser needs chromium,
capture needs librenderdoc and python3-renderdoc (tests/test_capture.py);
of the two Clustered tests that depend on VK_EXT_conservative_rasterization exactly one skips,
by what the device has. Exit 0: every skip justified; 1: a test skipped with its prerequisite
present (listed); 2: usage."""
import os
import re
import shutil
import sys
import xml.etree.ElementTree as ET

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ASSET_TESTS = re.compile(r"^(Scene\.(Sponza|Bunny|BunnyPlyFromAssets)|Assets/AssetScene\..*)$")
CONSERVATIVE = {"Clustered.AssignmentIsConservativeExtension", "Clustered.ExtensionWithoutDeviceSupportIsAnError"}
SLURM_TOOLS = ["slurmctld", "slurmd", "sbatch", "squeue", "scancel", "sinfo", "munged", "mungekey"]


def assets_present():
    return os.path.isdir(os.environ.get("SLC_ASSETS") or os.path.join(ROOT, "..", "shared", "assets"))


def have(tools):
    path = os.environ.get("PATH", "") + os.pathsep + "/usr/sbin"
    return all(shutil.which(t, path=path) for t in tools)


def unjustified(skipped):
    """The skipped tests whose prerequisites are present, with why each should have run."""
    bad = []
    for name in sorted(skipped):
        if ASSET_TESTS.match(name):
            if assets_present():
                bad.append((name, "the asset folder is present"))
        elif name in CONSERVATIVE:
            if CONSERVATIVE <= skipped:
                bad.append((name, "both conservative-rasterization tests skipped: one must run"))
        elif name == "slurm_sweep":
            if have(SLURM_TOOLS):
                bad.append((name, "slurm-wlm and munge are installed"))
        elif name == "capture":
            if os.path.exists("/usr/lib/librenderdoc.so") and os.path.exists(
                    "/usr/lib/python3/dist-packages/renderdoc.so"):
                bad.append((name, "librenderdoc and python3-renderdoc are installed"))
        elif name == "report_browser":
            if any(shutil.which(c) for c in ("chromium", "chromium-browser", "google-chrome")):
                bad.append((name, "chromium is installed"))
        else:
            bad.append((name, "no prerequisite of this test can be absent"))
    return bad


def main():
    if len(sys.argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    cases = ET.parse(sys.argv[1]).getroot().iter("testcase")
    skipped = {c.get("name") for c in cases if c.find("skipped") is not None}
    bad = unjustified(skipped)
    for name, why in bad:
        print(f"check_skips: {name} skipped, but {why}", file=sys.stderr)
    print(f"check_skips: {len(skipped)} skipped, {len(bad)} of them with their prerequisites present")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
