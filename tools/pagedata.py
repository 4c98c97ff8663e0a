"""Shared by the scripts that gather a page's numbers (robustness_data.py, perf_data.py, rotor_cases.py)."""
import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import safeio  # noqa: E402


def write_json_atomic(path, data):
    """Writes `data` as indented JSON to `path` atomically (safeio.write_atomic: a private temporary
    directory beside it, fsync, a rename), so a reader never sees half a file."""
    safeio.write_atomic(path, json.dumps(data, indent=2) + "\n")
