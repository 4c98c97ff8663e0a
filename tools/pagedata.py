"""Shared by the scripts that gather a page's numbers (robustness_data.py, perf_data.py, rotor_cases.py)."""
import json
import os


def write_json_atomic(path, data):
    """Writes `data` as indented JSON to `path` via a temporary file and a rename, so a reader never sees
    half a file."""
    tmp = path + ".tmp"
    with open(tmp, "w", encoding="utf-8") as f:
        json.dump(data, f, indent=2)
        f.write("\n")
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)
