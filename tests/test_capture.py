"""`slcbench run --capture FILE.rdc` on lavapipe: the capture opens through python3-renderdoc
(Debian's RenderDoc 1.24), replays, and its action list holds every timed pass of the run's
record by name (the VK_EXT_debug_utils labels); the run leaves only the record and the capture in
its folder; a bad path is an error before any device work.
   tests/test_capture.py SLCBENCH
Exit 0 pass, 1 fail, 77 skip (RenderDoc not installed: librenderdoc, python3-renderdoc)."""
import json
import os
import subprocess
import sys
import tempfile

RENDERDOC_PYTHON = "/usr/lib/python3/dist-packages"  # python3-renderdoc's module (renderdoc.so)
RENDERDOC_LIBRARY = "/usr/lib/librenderdoc.so"
BACKENDS = ["tiled", "clustered"]  # a compute-only backend and one with raster passes


def fail(message):
    print(f"test_capture: FAIL: {message}")
    sys.exit(1)


def label_names(path):
    """Names of every action in the capture at PATH, replayed on the local device."""
    import renderdoc as rd
    cap = rd.OpenCaptureFile()
    if cap.OpenFile(path, "", None) != rd.ResultCode.Succeeded:
        fail(f"{path}: RenderDoc cannot open it")
    status, controller = cap.OpenCapture(rd.ReplayOptions(), None)
    if status != rd.ResultCode.Succeeded:
        fail(f"{path}: RenderDoc cannot replay it: {status}")
    names, stack = set(), list(controller.GetRootActions())
    structured = controller.GetStructuredFile()
    while stack:
        action = stack.pop()
        names.add(action.GetName(structured))
        stack.extend(action.children)
    controller.Shutdown()
    cap.Shutdown()
    return names


def main():
    slcbench = sys.argv[1]
    if not os.path.exists(RENDERDOC_LIBRARY) or not os.path.exists(os.path.join(RENDERDOC_PYTHON, "renderdoc.so")):
        print("test_capture: skipped: RenderDoc is not installed (librenderdoc, python3-renderdoc)")
        sys.exit(77)
    sys.path.insert(0, RENDERDOC_PYTHON)
    import renderdoc as rd
    rd.InitialiseReplay(rd.GlobalEnvironment(), [])
    small = ["--scene", "cornell-box", "--resolution", "32x24", "--rsm", "8", "--frames", "1", "--warmup", "0",
             "--no-errors"]
    with tempfile.TemporaryDirectory() as tmp:
        bad = subprocess.run([slcbench, "run", *small, "--capture", os.path.join(tmp, "frame.txt")],
                             capture_output=True, text=True)
        if bad.returncode != 2 or "--capture" not in bad.stderr:
            fail(f"--capture frame.txt: exit {bad.returncode}, stderr {bad.stderr!r}: want exit 2 naming --capture")
        for backend in BACKENDS:
            folder = os.path.join(tmp, backend)
            os.mkdir(folder)
            record, capture = os.path.join(folder, "r.json"), os.path.join(folder, f"{backend}.rdc")
            run = subprocess.run([slcbench, "run", *small, "--backend", backend, "--out", record,
                                  "--capture", capture], capture_output=True, text=True)
            if run.returncode != 0:
                fail(f"{backend}: exit {run.returncode}: {run.stderr}")
            left = sorted(os.listdir(folder))
            if left != sorted(["r.json", f"{backend}.rdc"]):
                fail(f"{backend}: the folder holds {left}: want only the record and the capture")
            passes = json.load(open(record))["runs"][0]["passes"]
            missing = [p for p in passes if p not in label_names(capture)]
            if missing:
                fail(f"{backend}: timed passes {missing} are not in the capture's action list")
            print(f"test_capture: {backend}: {len(passes)} timed passes, all in the capture ({os.path.getsize(capture)} bytes)")
    rd.ShutdownReplay()
    print("test_capture: pass")


if __name__ == "__main__":
    main()
