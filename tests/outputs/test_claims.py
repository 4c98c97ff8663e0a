"""The words of the generated pages are predicates over their data.

- Each predicate of tools/claims.py, just inside and just outside its edge.
- claims.outcome() equals the binary's own outcome_words() (metrics.json `outcome`) on real runs of every
  kind the CLI can produce.
- No generated page calls a run a bare "ok", or uses the old "ok, not settled" words.
- No template writes a data quantifier (most, every, none, ...) by hand outside the reviewed method
  statements below: a new one fails here until it comes from a predicate or is reviewed in.
- The tornado figure depends only on the digits SENSITIVITY.md prints.
"""
import glob
import hashlib
import json
import math
import os
import re
import subprocess
import sys

import pytest

SRC = os.environ.get("QUADTRACK_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
sys.path.insert(0, os.path.join(SRC, "tools"))
import claims  # noqa: E402

BIN = os.environ.get("QUADTRACK_BIN")


# --- each predicate at its edges ------------------------------------------------------------------

def test_how_often_at_its_edges():
    assert claims.how_often(0, 0) == "no case counted"
    assert claims.how_often(3, 3) == "every"
    assert claims.how_often(0, 3) == "none"
    assert claims.how_often(2, 3) == "most"   # more than half
    assert claims.how_often(2, 4) == "some"   # exactly half is not most
    assert claims.how_often(3, 5) == "most"
    assert claims.how_often(1, 24) == "some"
    assert claims.count_of(28, 36) == "28 of 36 (most)"
    assert claims.count_of(18, 36) == "18 of 36 (some)"


def test_share_phrase_at_its_edges():
    # The sentence "sits on the polygon for most of the circle" stood beside a 10 % share.
    assert claims.share_phrase(0.10) == "on 10 % of the steps (a minority)"
    assert claims.share_phrase(0.5) == "on 50 % of the steps (a minority)"  # half is not most
    assert claims.share_phrase(0.51) == "on 51 % of the steps (most)"
    assert claims.share_phrase(0.0) == "on no step"
    assert claims.share_phrase(1.0) == "on every step"
    assert claims.share_phrase(0.004) == "on 0.4 % of the steps (a minority)"


def test_within_and_all_met_at_their_edges():
    assert claims.within(150000, 150000) == "met (150,000 ≤ 150,000)"
    assert claims.within(150001, 150000) == "**missed** (150,001 > 150,000)"
    assert claims.within(20.13, 24.68) == "met (20 ≤ 25)"
    # Below 10: two significant digits of the smaller number (two small numbers never print as "0 ≤ 0");
    # and more digits just outside a tie, so that the numbers agree with the word.
    assert claims.within(0.22, 0.47) == "met (0.22 ≤ 0.47)"
    assert claims.within(5.26, 0.60) == "**missed** (5.26 > 0.60)"
    assert claims.within(0.2204, 0.2203) == "**missed** (0.2204 > 0.2203)"
    assert claims.within(0.2203, 0.2203) == "met (0.22 ≤ 0.22)"
    assert claims.within(0.0, 0.0) == "met (0 ≤ 0)"
    assert claims.within(0.0, 3e-5) == "met (0.000000 ≤ 0.000030)"  # a zero takes the other's digits
    assert claims.within(1e-20, 1.0000001e-20) == "met (%s ≤ %s)" % ("{:.27f}".format(1e-20), "{:.27f}".format(1.0000001e-20))
    assert claims.within(math.inf, 1.0) == "**missed** (inf > 1.0)"  # no digits to take from an infinity
    assert claims.within(math.inf, math.inf) == "met (inf ≤ inf)"
    assert claims.all_met([True] * 9) == "every target is met (9 of 9)"
    assert claims.all_met([True] * 8 + [False]) == "8 of 9 targets are met"
    assert claims.all_met([]) == "0 of 0 targets are met"  # nothing checked is not "every target met"


def test_outcome_words_at_their_edges():
    assert claims.outcome("ok", True, True, 0.05, 0.1) == "settled"
    assert claims.outcome("ok", False, False, 0.0, 0.1) == "settling not observed"
    assert claims.outcome("ok", False, True, 2.15, 0.1) == "bounded, not settled (max error 2.15 m)"
    # Just outside the tolerance: enough digits to show it outside, never "max error 0.1 m".
    assert claims.outcome("ok", False, True, 0.1001, 0.1) == "bounded, not settled (max error 0.1001 m)"
    for failed in ("diverged", "controller_failed", "invalid_config"):
        assert claims.outcome(failed, False, True, 1.0, 0.1) == failed
    for words in (claims.outcome(s, a, b, 1.0, 0.1) for s in ("ok", "diverged") for a in (True, False)
                  for b in (True, False)):
        assert words != "ok"


# --- the same words as the binary ---------------------------------------------------------------

def _run(tmp_path, name, scenario, sets=()):
    out = tmp_path / name
    cmd = [BIN, "run", scenario, "--out", str(out), "--no-log"]
    for s in sets:
        cmd += ["--set", s]
    subprocess.run(cmd, check=True, capture_output=True, timeout=300)
    with open(out / "metrics.json", encoding="utf-8") as f:
        return json.load(f)


@pytest.mark.skipif(not BIN, reason="needs QUADTRACK_BIN (ctest sets it)")
def test_outcome_is_the_binarys_on_every_kind_of_run(tmp_path):
    scen = os.path.join(SRC, "scenarios")
    hover = tmp_path / "hover.yaml"
    hover.write_text("name: hover\nduration_s: 8\nreference: {type: hover}\n", encoding="utf-8")
    runs = {
        "settled": _run(tmp_path, "a", str(hover)),
        # The prefilter at 5 rad/s on the +40 % circle: a 2 m chase, bounded.
        "bounded": _run(tmp_path, "b", os.path.join(scen, "paper_circle.yaml"),
                        ["controller.outer.prefilter_bandwidth_radps=5"]),
        # Ends 2 s after its last step that acts: no row left in the final window.
        "unobserved": _run(tmp_path, "c", os.path.join(scen, "paper_circle.yaml"), ["duration_s=12"]),
        "diverged": _run(tmp_path, "d", os.path.join(scen, "paper_helix.yaml"),
                         ["disturbances=[{type: step, t_s: 1, force_n: [30, 0, 0]}]", "duration_s=20"]),
    }
    expected_start = {"settled": "settled", "bounded": "bounded, not settled (max error ",
                      "unobserved": "settling not observed", "diverged": "diverged"}
    for kind, m in runs.items():
        assert m["outcome"].startswith(expected_start[kind]), (kind, m["outcome"])
        s = m["settled"]
        mine = claims.outcome(m["status"], s["settled"], s["observed"], s["max_position_error_m"], s["tolerance_m"])
        assert mine == m["outcome"], kind
        assert m["rejected_updates"] == 0 and m["controller_updates"] > 0, kind


def test_vector_env_verdicts_at_their_edges(tmp_path):
    # PERFORMANCE.md's "met" for VectorEnv's rate and its per-core ratio, at the target and just below it.
    import perf_data

    def verdicts(rate, ratio):
        single = 1e5
        v = {"vector_2_threads": {"median_per_s": rate}, "vector_1_thread": {"median_per_s": rate / 2},
             "single_env": {"median_per_s": single}, "per_core_ratio": ratio}
        path = tmp_path / "vector.json"
        path.write_text(json.dumps(v))
        d = perf_data.vector_data(str(path))
        return d["met"], d["ratio_met"]

    target, ratio = perf_data.VECTOR_TARGET_PER_S, perf_data.VECTOR_PER_CORE_RATIO_TARGET
    assert verdicts(target, ratio) == (True, True)
    assert verdicts(target * (1 - 1e-9), ratio * (1 - 1e-9)) == (False, False)
    assert perf_data.vector_data(str(tmp_path / "absent.json")) is None  # not measured: no section


# --- the pages ------------------------------------------------------------------------------------

def generated_pages():
    pages = []
    for p in sorted(glob.glob(os.path.join(SRC, "docs", "*.md"))):
        with open(p, encoding="utf-8") as f:
            text = f.read()
        if text.startswith("<!-- Generated by quadtrack"):
            pages.append((os.path.basename(p), text))
    return pages


def test_every_generated_page_is_checked():
    names = {n for n, _ in generated_pages()}
    for page in ("RESULTS.md", "COMPARISON.md", "SENSITIVITY.md", "ROBUSTNESS.md", "ROTOR_FLIGHT.md",
                 "CONSTRAINED_MPC.md", "EMBEDDED.md", "YAW_TRACKING.md"):
        assert page in names, page


# Prose that gives a run's outcome as a bare "ok": "ends ok", "ending ok", "Status: ok".
BARE_OK_PROSE = re.compile(r"\b(ends|ending|Status:|status:)\s+`?ok`?(?![\w,])")


def test_no_generated_page_calls_a_run_a_bare_ok():
    bad = []
    for name, text in generated_pages():
        for k, line in enumerate(text.splitlines(), 1):
            if "ok, not settled" in line or "ok, settling not observed" in line:
                bad.append(f"{name}:{k}: the old words: {line.strip()[:100]}")
            for m in BARE_OK_PROSE.finditer(line):
                bad.append(f"{name}:{k}: prose gives an outcome as a bare ok: ...{line[max(0, m.start() - 30):m.end() + 30]}...")
            if not line.lstrip().startswith("|"):
                continue
            for cell in line.strip().strip("|").split("|"):
                word = cell.strip().strip("*`").strip()
                if re.fullmatch(r"ok(,.*| \(.*)?", word):
                    bad.append(f"{name}:{k}: a cell says {word!r}")
    assert not bad, "\n".join(bad)


# Quantifiers a template writes in its own words. Every one left is a statement of method or of a test
# (what the code does by construction, what a test checks), not a count of the page's data; a count comes
# from tools/claims.py. A new one fails this test until it is one or the other.
QUANTIFIERS = re.compile(r"\b((?<!at )most|mostly|every|none|never|always)\b", re.I)  # "at most" is a bound
METHOD = {
    "COMPARISON.md.j2": ["every number comes from that run", 'on every page "nominal"', "flies at every vertex",
                         "and none vertically"],
    "CONSTRAINED_MPC.md.j2": ["what every experiment of the paper uses", "the limit on every move",
                              "the tilt never exceeds", "convergence from every state", "feasible at every step",
                              "repeating it on every move meets every row", "free on every move",
                              "the issue's ask, every circle", "on every move, the thrust bounds",
                              "replanned every step"],
    "EMBEDDED.md.j2": ["every size fixed", "flips every byte of a blob: every edit", "with every move on its",
                       "lists every frame", "confirms at every start", "executes most integer",
                       "(every instruction single-cycle", "(every instruction also waiting",
                       "Every update kind of every flight", "once every 100 ms", "every product and sum",
                       "the QP can always repeat", "needs, every inner period", "soft-double helpers linked | none",
                       "every value the image reports is checked"],
    "HINF.md.j2": ["every condition of the Theorem", "the same for every γ"],
    "PERFORMANCE.md.j2": ["can issue at most", "Every update and each loop", "most of it dynamic linking",
                          "into every process", "most of it six libm calls"],
    "RESULTS.md.j2": ["Every number below is computed", "MPC every", "after every step the mean error",
                      'none: "smooth" has no number', "by the MPC every Δt"],
    "ROBUSTNESS.md.j2": ["every number below comes", "over every run that ended"],
    "ROTOR_FLIGHT.md.j2": ["every case is one", "Every case", "every preset is a quad-x",
                           "is every controller as the scenario leaves it", "of every vehicle here",
                           "every rotor thrusts", "0 in every RotorPy preset", "experiments never set it",
                           "the force never pushes", "every 1 ms period", "in every ISE", "and has none;",
                           "never as settled"],
    "SENSITIVITY.md.j2": ["Every configuration below is", "for every count, range and bar",
                          "left out of every range", "on one axis for every panel", "every run ends before",
                          "Every bandwidth probed settles", "(every nominal ratio within", "move the ratios most",
                          "(every ratio within", "Every pair of them", "a step every Δt", "in every row, H0"],
    "compare_body.j2": ["(never bold)", "every controller shares", "won by none"],
    # The setting's definition (control/yaw_tracking.hpp, cascade.cpp: evaluated in each update).
    "YAW_TRACKING.md.j2": ["from the present setpoint at every inner step"],
}


# Quantifiers that introduce a list the template computes (the predicate is the list: every vehicle named
# after "settles every case on" is one for which the loop found every case settled).
COMPUTED = {
    "ROTOR_FLIGHT.md.j2": ["settles every case on", "already settle every case"],
}


def template_literal_text(path):
    with open(path, encoding="utf-8") as f:
        t = f.read()
    t = re.sub(r"\{\{.*?\}\}|\{%.*?%\}|\{#.*?#\}", " ", t, flags=re.S)  # what the data fills in
    t = re.sub(r"`[^`]*`", " ", t)  # code spans name things; they do not count
    return re.sub(r"\s+", " ", t)


def test_templates_write_no_quantifier_by_hand():
    unreviewed = []
    for path in sorted(glob.glob(os.path.join(SRC, "tools", "templates", "*.j2"))):
        name = os.path.basename(path)
        text = template_literal_text(path)
        allowed = [re.sub(r"\s+", " ", a) for a in METHOD.get(name, []) + COMPUTED.get(name, [])]
        spans = [(m.start(), m.end()) for a in allowed for m in re.finditer(re.escape(a), text)]
        for m in QUANTIFIERS.finditer(text):
            if not any(a <= m.start() < b for a, b in spans):
                unreviewed.append(f"{name}: ...{text[max(0, m.start() - 40):m.end() + 40]}...")
    assert not unreviewed, "quantifiers written by hand (use tools/claims.py, or review them in):\n" + "\n".join(unreviewed)


def test_the_method_list_names_only_what_is_there():
    # A reviewed phrase that no longer occurs is dropped, so the list cannot grow stale and let a new
    # sentence that happens to contain an old phrase through.
    stale = []
    for name, phrases in list(METHOD.items()) + list(COMPUTED.items()):
        text = template_literal_text(os.path.join(SRC, "tools", "templates", name))
        stale += [f"{name}: {p}" for p in phrases if re.sub(r"\s+", " ", p) not in text]
    assert not stale, "\n".join(stale)


# --- figures that depend only on what the page prints ---------------------------------------------

def _sensitivity_json(eps):
    """A sensitivity.json with two settings, every ratio at a value whose last printed digit (%.3f) is
    stable under ±eps."""
    def r(base):
        return [v + eps for v in base]
    shipped = r([0.9792, 0.9721, 2.0652, 1.0001, 1.0003, 0.9998])
    level = {"result": {"circle_settled": True}}
    return {
        "shipped": {"ratio": shipped},
        "paper_ratio": [1.176, 1.264, 1.408, 2.031, 2.831, 0.983],
        "factors": [
            {"name": "prefilter bandwidth", "low": r([0.9412, 0.9491, 1.5202, 0.9998, 0.9999, 0.9997]),
             "high": r([1.1012, 1.1772, 2.1232, 1.0002, 1.0571, 1.0001]), "levels": [level]},
            {"name": "baseline R_z", "low": shipped, "high": r([0.9792, 0.9721, 3.1772, 1.0001, 1.0003, 0.9998]),
             "levels": [level, {"result": {"circle_settled": False}}]},
        ],
    }


def test_the_tornado_depends_only_on_the_printed_digits(tmp_path):
    pytest.importorskip("matplotlib")
    digests = []
    for k, eps in enumerate((0.0, 3e-5, -3e-5)):  # below the page's third decimal
        data = tmp_path / f"s{k}.json"
        data.write_text(json.dumps(_sensitivity_json(eps)), encoding="utf-8")
        png = tmp_path / f"t{k}.png"
        subprocess.run([sys.executable, os.path.join(SRC, "tools", "plot_sensitivity.py"), str(data), str(png)],
                       check=True, timeout=120)
        digests.append(hashlib.sha256(png.read_bytes()).hexdigest())
    assert digests[0] == digests[1] == digests[2]
    # A change the page does print moves the figure: the check can fail.
    moved = _sensitivity_json(0.0)
    moved["factors"][1]["high"][2] += 0.5
    data = tmp_path / "moved.json"
    data.write_text(json.dumps(moved), encoding="utf-8")
    png = tmp_path / "moved.png"
    subprocess.run([sys.executable, os.path.join(SRC, "tools", "plot_sensitivity.py"), str(data), str(png)],
                   check=True, timeout=120)
    assert hashlib.sha256(png.read_bytes()).hexdigest() != digests[0]
