"""A pytest plugin (`-p pytest_tmp`, with tests/ on PYTHONPATH; ctest passes both). Every temporary folder
of a run (tmp_path) lives under one folder, TMPDIR/quadtrack-pytest-PID, removed when the run ends;
pytest by itself keeps the last three runs' under TMPDIR/pytest-of-USER. So a test run leaves nothing in
the temporary directory. Give --basetemp to keep them for a look."""
import os
import shutil
import tempfile

_OURS = None


def pytest_configure(config):
    global _OURS
    if config.option.basetemp is None:
        _OURS = os.path.join(tempfile.gettempdir(), f"quadtrack-pytest-{os.getpid()}")
        config.option.basetemp = _OURS


def pytest_unconfigure(config):
    if _OURS is not None:
        shutil.rmtree(_OURS, ignore_errors=True)
