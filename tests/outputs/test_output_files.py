"""The files people open outside quadtrack: .mat (read back by scipy and h5py, as MATLAB would), the
offline HTML pages of `quadtrack view` (loaded by headless Chromium with the network off) and the flight
animation of `quadtrack animate`. Run by ctest (Outputs.pytest) against the built CLI."""
import csv
import json
import math
import os
import re
import shutil
import subprocess
import sys

import numpy as np
import pytest

BIN = os.environ["QUADTRACK_BIN"]
SRC = os.environ["QUADTRACK_SOURCE_DIR"]
SCEN = os.path.join(SRC, "scenarios")


def quadtrack(*args, check=True):
    r = subprocess.run([BIN, *args], capture_output=True, text=True, timeout=600)
    if check:
        assert r.returncode == 0, r.stdout + r.stderr
    return r


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """The paper helix with both MAT versions, once for the module."""
    base = tmp_path_factory.mktemp("mat")
    out5, out73 = str(base / "v5"), str(base / "v73")
    quadtrack("run", os.path.join(SCEN, "paper_helix.yaml"), "--mat", "--out", out5)
    quadtrack("run", os.path.join(SCEN, "paper_helix.yaml"), "--mat", "--mat-version", "7.3", "--out", out73)
    return out5, out73


def read_csv(path):
    with open(path, newline="") as f:
        r = csv.reader(f)
        header = next(r)
        rows = list(r)
    return header, rows


def same_as_csv_text(name, values, texts):
    """The .mat holds the full double; the CSV prints t to the microsecond and everything else to 9
    significant digits (std::to_chars general 9, as C's %.9g). Printed the same way, the .mat value must
    give the CSV's number exactly: agreement to the last digit the CSV has."""
    for v, s in zip(values, texts):
        shown = f"{v:.6f}" if name == "t" else f"{v:.9g}"
        assert float(shown) == float(s), (name, v, s)


def check_metrics(m, j, path=""):
    """A metrics struct equals metrics.json exactly (doubles to the bit, strings, booleans)."""
    for k, v in j.items():
        got = m[k]
        if isinstance(v, dict):
            check_metrics(got, v, path + k + ".")
        elif isinstance(v, bool):
            assert bool(got) == v, path + k
        elif isinstance(v, (int, float)):
            assert float(got) == float(v), (path + k, got, v)
        elif isinstance(v, str):
            # MATLAB's '' is a 0×0 char, which scipy hands back as an empty array.
            assert got == v or (v == "" and np.size(got) == 0), (path + k, got, v)
        elif v is None:
            assert np.size(got) == 0, path + k
        elif isinstance(v, list) and v and all(isinstance(r, list) and len(r) == len(v[0]) for r in v):
            # Rows of numbers (the plant's inertia) come back as the m x n matrix, not a cell array.
            assert np.shape(got) == (len(v), len(v[0])), (path + k, np.shape(got))
            assert np.array_equal(np.asarray(got, dtype=float), np.array(v, dtype=float)), path + k


def test_mat_v5_reads_back_in_scipy_as_the_csv_and_json(runs):
    import scipy.io as sio  # python3-scipy, installed by scripts/setup.sh
    out5, _ = runs
    m = sio.loadmat(os.path.join(out5, "trajectory.mat"), squeeze_me=True, struct_as_record=False)
    header, rows = read_csv(os.path.join(out5, "trajectory.csv"))
    traj = m["trajectory"]
    assert sorted(traj._fieldnames) == sorted(header)
    for k, name in enumerate(header):
        col = np.atleast_1d(getattr(traj, name))
        assert col.shape == (len(rows),), name
        same_as_csv_text(name, col, [r[k] for r in rows])
    with open(os.path.join(out5, "metrics.json")) as f:
        j = json.load(f)

    def as_dict(s):
        return {k: (as_dict(v) if hasattr(v, "_fieldnames") else v) for k, v in ((k, getattr(s, k)) for k in s._fieldnames)}
    check_metrics(as_dict(m["metrics"]), j)
    J = np.asarray(m["metrics"].plant.inertia_kgm2)
    assert J.shape == (3, 3) and np.array_equal(J, J.T)  # the tensor, as MATLAB's J(1, 2) reads it
    with open(os.path.join(out5, "scenario.yaml"), encoding="utf-8") as f:
        assert m["scenario"] == f.read()


def test_mat_v73_reads_back_in_h5py_as_the_csv_and_json(runs):
    import h5py  # python3-h5py, installed for the tests by scripts/setup.sh (QUADTRACK_TEST_PACKAGES=1)
    _, out73 = runs
    header, rows = read_csv(os.path.join(out73, "trajectory.csv"))
    with h5py.File(os.path.join(out73, "trajectory.mat"), "r") as f:
        assert f["trajectory"].attrs["MATLAB_class"] == b"struct"
        for k, name in enumerate(header):
            col = np.asarray(f["trajectory"][name]).ravel()  # MATLAB column vectors are stored transposed
            assert col.shape == (len(rows),), name
            same_as_csv_text(name, col, [r[k] for r in rows])

        def read(node):
            if isinstance(node, h5py.Group):
                return {k: read(node[k]) for k in node.keys()}
            cls = node.attrs.get("MATLAB_class", b"")
            data = np.asarray(node)
            if cls == b"char":
                return "".join(chr(c) for c in data.ravel()) if node.attrs.get("MATLAB_empty", 0) == 0 else ""
            if cls == b"logical":
                return bool(data.ravel()[0])
            return data.ravel()[0] if data.size == 1 and node.attrs.get("MATLAB_empty", 0) == 0 else data
        with open(os.path.join(out73, "metrics.json")) as fj:
            check_metrics(read(f["metrics"]), json.load(fj))
        text = "".join(chr(c) for c in np.asarray(f["scenario"]).ravel())
    with open(os.path.join(out73, "scenario.yaml"), encoding="utf-8") as fy:
        assert text == fy.read()


def test_sweep_writes_runs_mat_with_every_column(tmp_path):
    import scipy.io as sio
    out = str(tmp_path / "sweep")
    quadtrack("sweep", os.path.join(SCEN, "circle_uncertainty.yaml"), "--sampling", "vertices", "--no-figures", "--mat",
              "--set", "duration_s=5", "--out", out)
    m = sio.loadmat(os.path.join(out, "runs.mat"), squeeze_me=True, struct_as_record=False)
    header, rows = read_csv(os.path.join(out, "runs.csv"))
    for k, name in enumerate(header):
        col = np.atleast_1d(getattr(m["runs"], name))
        assert len(col) == len(rows) == 16, name
        if name not in ("status", "status_reason"):  # numbers whatever the data (NaN where empty)
            assert np.asarray(col).dtype.kind == "f", (name, np.asarray(col).dtype)
        for v, r in zip(col, rows):
            if name in ("status", "status_reason"):
                assert (v if isinstance(v, str) else "") == r[k], name
            elif r[k]:
                assert v == float(r[k]), (name, v, r[k])  # runs.csv prints shortest round-trip doubles
    with open(os.path.join(out, "summary.json")) as f:
        assert float(m["summary"].runs) == json.load(f)["runs"]
    # Two shards merged with --mat give the same table as the unsharded sweep.
    shards = []
    for k in (1, 2):
        shards.append(str(tmp_path / f"shard{k}"))
        quadtrack("sweep", os.path.join(SCEN, "circle_uncertainty.yaml"), "--sampling", "vertices", "--no-figures",
                  "--set", "duration_s=5", "--shard", f"{k}/2", "--out", shards[-1])
    merged = str(tmp_path / "merged")
    quadtrack("merge", *shards, "--mat", "--out", merged)
    mm = sio.loadmat(os.path.join(merged, "runs.mat"), squeeze_me=True, struct_as_record=False)
    def norm(v):  # '' comes back as an empty array; NaN (an empty numeric field) equals itself here
        if isinstance(v, np.ndarray) and v.size == 0:
            return ""
        return "nan" if isinstance(v, float) and v != v else v
    for name in header:
        a, b = np.atleast_1d(getattr(m["runs"], name)), np.atleast_1d(getattr(mm["runs"], name))
        assert len(a) == len(b) == 16 and [norm(x) for x in a] == [norm(y) for y in b], name


def test_octave_loads_both_versions_if_present(runs):
    octave = shutil.which("octave-cli")
    if octave is None:
        pytest.skip("octave-cli is not installed (optional)")
    for d in runs:
        r = subprocess.run([octave, "--no-gui", "--quiet", "--eval",
                            f"s = load('{os.path.join(d, 'trajectory.mat')}'); printf('%d %.9g', numel(s.trajectory.t), s.metrics.ise.x)"],
                           capture_output=True, text=True, timeout=120)
        assert r.returncode == 0, r.stderr
        with open(os.path.join(d, "metrics.json")) as f:
            want = json.load(f)["ise"]["x"]
        n, ise = r.stdout.split()
        assert int(n) == 4001 and float(ise) == float(f"{want:.9g}")


def test_mat_version_is_checked(tmp_path):
    r = quadtrack("run", os.path.join(SCEN, "hover_steps.yaml"), "--mat", "--mat-version", "6", "--out", str(tmp_path / "x"),
                  check=False)
    assert r.returncode == 2 and "--mat-version" in r.stderr


# --- quadtrack view ----------------------------------------------------------------------------------

EXTERNAL = re.compile(r"<(script|link|img|iframe)\b[^>]*\b(src|href)\s*=", re.I)


def chromium():
    for name in ("chromium", "chromium-browser", "google-chrome"):
        p = shutil.which(name)
        if p:
            return p
    pytest.fail("chromium is not installed: scripts/test.sh installs it (QUADTRACK_TEST_PACKAGES=1)")


def console_errors(stderr):
    return [line for line in stderr.splitlines()
            if "CONSOLE" in line and re.search(r"Uncaught|TypeError|ReferenceError|SyntaxError|net::ERR", line)]


def load_offline(page, shot, dom=True):
    """Headless Chromium with every network request sent to a dead proxy: the page must render (plotly's
    SVG in the DOM), log no console error, and give a screenshot that is not blank. Each load costs about
    9 s here (parsing the embedded 8.6 MB plotly.js), so `dom=False` skips the DOM dump."""
    common = [chromium(), "--headless", "--no-sandbox", "--disable-gpu", "--proxy-server=127.0.0.1:9",
              "--proxy-bypass-list=<-loopback>", "--virtual-time-budget=5000", "--window-size=1280,1600",
              "--enable-logging=stderr", "--v=0"]
    url = "file://" + os.path.abspath(page)
    if dom:
        d = subprocess.run(common + ["--dump-dom", url], capture_output=True, text=True, timeout=180)
        assert d.returncode == 0, d.stderr[-2000:]
        assert "main-svg" in d.stdout, "plotly did not draw (no main-svg in the DOM)"
        assert not console_errors(d.stderr), console_errors(d.stderr)
    r = subprocess.run(common + [f"--screenshot={shot}", url], capture_output=True, text=True, timeout=180)
    assert r.returncode == 0 and os.path.exists(shot), r.stderr[-2000:]
    assert not console_errors(r.stderr), console_errors(r.stderr)
    import matplotlib.image as mpimg
    img = mpimg.imread(shot)
    colours = np.unique((img[..., :3] * 255).astype(np.uint8).reshape(-1, 3), axis=0)
    assert len(colours) > 50, f"the screenshot has only {len(colours)} colours: blank"


def test_view_run_page_is_self_contained_and_renders_offline(tmp_path):
    # 8 s of the helix (its first three disturbance steps): what a browser draws is the same as for 40 s,
    # in a fifth of the test's time.
    out5 = str(tmp_path / "helix")
    quadtrack("run", os.path.join(SCEN, "paper_helix.yaml"), "--set", "duration_s=8", "--out", out5)
    page = str(tmp_path / "run.html")
    quadtrack("view", out5, "--out", page)
    with open(page, encoding="utf-8") as f:
        text = f.read()
    assert not EXTERNAL.findall(text), EXTERNAL.findall(text)[:3]
    header, rows = read_csv(os.path.join(out5, "trajectory.csv"))
    # The data are in the page: the last logged x, as the page rounds it (7 significant digits).
    x_last = float(rows[-1][header.index("x")])
    assert f"{float(f'{x_last:.7g}')!r}" in text
    assert "ISE" in text and "paper_helix" in text
    load_offline(page, str(tmp_path / "run.png"))


def test_view_sweep_and_index(tmp_path):
    out = str(tmp_path / "sweep")
    quadtrack("sweep", os.path.join(SCEN, "circle_uncertainty.yaml"), "--sampling", "vertices", "--no-figures",
              "--set", "duration_s=5", "--out", out)
    run = str(tmp_path / "run")
    quadtrack("run", os.path.join(SCEN, "hover_steps.yaml"), "--set", "duration_s=5", "--out", run)
    index = str(tmp_path / "report.html")
    quadtrack("view", out, run, "--out", index)
    with open(index, encoding="utf-8") as f:
        text = f.read()
    assert "sweep/view.html" in text and "run/view.html" in text
    with open(os.path.join(out, "view.html"), encoding="utf-8") as f:
        sweep_page = f.read()
    assert "failed" in sweep_page and "worst ISE" in sweep_page and not EXTERNAL.findall(sweep_page)
    load_offline(os.path.join(out, "view.html"), str(tmp_path / "sweep.png"), dom=False)


def test_view_refuses_a_directory_that_is_not_a_result_and_a_file_it_did_not_write(runs, tmp_path):
    r = quadtrack("view", str(tmp_path), "--out", str(tmp_path / "x.html"), check=False)
    assert r.returncode == 2 and "not a quadtrack" in r.stderr
    assert not os.path.exists(tmp_path / "x.html")
    mine = tmp_path / "notes.html"
    mine.write_text("<p>my notes</p>")
    r = quadtrack("view", runs[0], "--out", str(mine), check=False)
    assert r.returncode == 2 and "not a file quadtrack wrote" in r.stderr
    assert mine.read_text() == "<p>my notes</p>"


# --- quadtrack animate -------------------------------------------------------------------------------

def test_animate_renders_the_frames_of_the_window(runs, tmp_path):
    import PIL.Image as PIL  # Pillow comes with python3-matplotlib
    out5, _ = runs
    gif = str(tmp_path / "flight.gif")
    r = quadtrack("animate", out5, "--out", gif, "--end", "2", "--fps", "10", "--size", "160x120")
    assert "frames" in r.stdout
    with PIL.open(gif) as im:
        # 0 … 2 s at 10 frames per second of real time: 21 frames.
        assert im.n_frames == 21
        im.seek(0)
        first = np.asarray(im.convert("RGB"), dtype=np.int16)
        im.seek(im.n_frames - 1)
        last = np.asarray(im.convert("RGB"), dtype=np.int16)
        assert first.shape == (120, 160, 3)
    # The vehicle moved and the trail grew: the frames differ in more than a few pixels.
    assert np.count_nonzero(np.abs(first - last).sum(axis=2)) > 100


def test_animate_does_not_replace_an_existing_file(runs, tmp_path):
    mine = tmp_path / "holiday.gif"
    mine.write_bytes(b"GIF89a mine")
    r = quadtrack("animate", runs[0], "--out", str(mine), "--end", "0.2", check=False)
    assert r.returncode == 2 and "exists" in r.stderr
    assert mine.read_bytes() == b"GIF89a mine"


def test_animate_refuses_a_negative_time_by_its_option(runs, tmp_path):
    # --end -5 was taken as "the end of the run" (the default's -1 sentinel) and the whole run was drawn.
    for opt in ("--end", "--start"):
        gif = tmp_path / "x.gif"
        r = quadtrack("animate", runs[0], "--out", str(gif), opt, "-5", check=False)
        assert r.returncode == 2 and opt in r.stderr and "-5" in r.stderr, r.stderr
        assert not gif.exists()
    # and the tool itself, run directly, says the same
    r = subprocess.run([sys.executable, os.path.join(SRC, "tools", "animate.py"), str(runs[0]), "--out",
                        str(tmp_path / "y.gif"), "--end", "-5"], capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "--end" in r.stderr and ">= 0" in r.stderr, r.stderr


def test_animate_refuses_a_run_without_its_trajectory(tmp_path):
    d = str(tmp_path / "nolog")
    quadtrack("run", os.path.join(SCEN, "hover_steps.yaml"), "--no-log", "--out", d)
    r = quadtrack("animate", d, "--out", str(tmp_path / "x.gif"), check=False)
    assert r.returncode == 2 and "trajectory.csv" in r.stderr


def page_traces(text):
    """Every trace of every plotly figure of a page (the JSON arrays handed to Plotly.newPlot)."""
    traces, decoder = [], json.JSONDecoder()
    for call in re.finditer(r'Plotly\.newPlot\(\s*"[^"]*",\s*', text):  # a figure's call (plotly.js has others)
        traces += decoder.raw_decode(text, call.end())[0]
    return traces


def test_view_of_a_long_run_decimates_every_trace_and_keeps_a_spike(tmp_path):
    # 3,000 s at the default 100 Hz log: 300,001 rows. Undecimated, view took 36 s and 1.7 GB and wrote a
    # 126 MB page.
    run = str(tmp_path / "long")
    quadtrack("run", os.path.join(SCEN, "hover_steps.yaml"), "--set", "duration_s=3000", "--out", run)
    csv_file = os.path.join(run, "trajectory.csv")
    header, rows = read_csv(csv_file)
    assert len(rows) == 300001
    # A one-row spike in x, where no stride-based thinning would land on it by chance (view reads files
    # as they are: it checks their form, not the run's manifest).
    spike_row, spike = 123457, 7.654321
    rows[spike_row][header.index("x")] = repr(spike)
    with open(csv_file, "w", newline="") as f:
        csv.writer(f).writerows([header] + rows)
    page = str(tmp_path / "long.html")
    import time
    start = time.monotonic()
    quadtrack("view", run, "--out", page)
    # Printed, not asserted: on a 2-core machine shared with other builds the time varies several-fold; the
    # bounds below are on the page itself, which is deterministic.
    print(f"view of a 3000 s run: {time.monotonic() - start:.1f} s, {os.path.getsize(page) / 1e6:.1f} MB")
    # plotly.js is 3.5 MB of it; the traces at most 5000 points each (view.MAX_POINTS).
    assert os.path.getsize(page) < 15e6
    with open(page, encoding="utf-8") as f:
        text = f.read()
    assert "decimated to at most 5000 of 300001 samples per trace" in text
    traces = page_traces(text)
    assert len(traces) > 20  # the 3-D path, its reference and every time series
    for tr in traces:
        assert len(tr["x"]) <= 5000, (tr.get("name"), len(tr["x"]))
    # The spike is drawn at its height in the x time series and in the 3-D path.
    assert any(tr.get("type") == "scatter" and max(tr["y"]) == spike for tr in traces)
    assert any(tr.get("type") == "scatter3d" and max(tr["x"]) == spike for tr in traces)
    # ... and the run's end is still the last point drawn.
    t_last = float(rows[-1][header.index("t")])
    assert all(tr["x"][-1] == t_last for tr in traces if tr.get("type") == "scatter")
