"""The shell scripts that write results (scripts/constrained_mpc.sh, rotor_flight.sh, robustness.sh) under
quadtrack's one ownership rule, which tools/safeio.py reaches through `quadtrack files`: the listing the
binary writes for a published folder is every file with its FNV-1a 64 (checked here by an independent
implementation), a folder publish_dir made is one the binary may replace and, once a user adds to it,
refuses, as dir_refusal does; publish_dir and `safeio.py copy` never replace or follow what is not
quadtrack's; and the scripts' stage / trap / publish pattern, run by a stand-in with the same lines,
leaves the target untouched and no staging behind when a step fails, is interrupted or is refused.

The tests that run the binary take it from QUADTRACK_BIN (set by ctest), else build/bin/quadtrack in the
source tree, and are skipped only when it is absent."""
import json
import os
import re
import signal
import stat
import struct
import subprocess
import sys
import time
import zlib

import pytest

SRC = os.environ.get("QUADTRACK_SOURCE_DIR") or os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
TOOLS = os.path.join(SRC, "tools")
SAFEIO = os.path.join(TOOLS, "safeio.py")
BIN = os.environ.get("QUADTRACK_BIN") or os.path.join(SRC, "build", "bin", "quadtrack")
HOVER = os.path.join(SRC, "scenarios", "hover_steps.yaml")
CIRCLE_UNCERTAINTY = os.path.join(SRC, "scenarios", "circle_uncertainty.yaml")
PY = "/usr/bin/python3"
SCRIPTS = ["constrained_mpc.sh", "rotor_flight.sh", "robustness.sh", "yaw_tracking.sh"]
ADVICE = "nothing was written. Choose another --out, or move it away yourself"

sys.path.insert(0, TOOLS)
import safeio  # noqa: E402

needs_bin = pytest.mark.skipif(not os.access(BIN, os.X_OK), reason=f"the quadtrack binary is not built ({BIN})")


# --- helpers -----------------------------------------------------------------------------------------

def quadtrack(*args, timeout=300):
    return subprocess.run([BIN, *args], capture_output=True, text=True, timeout=timeout, cwd=SRC)


def run_into(out, duration="1"):
    """A small `quadtrack run` into `out`; asserts it succeeded."""
    r = quadtrack("run", HOVER, "--no-log", "--set", f"duration_s={duration}", "--out", str(out))
    assert r.returncode == 0, r.stdout + r.stderr
    return r


def safeio_cli(*args, timeout=60):
    return subprocess.run([PY, SAFEIO, *map(str, args)], capture_output=True, text=True, timeout=timeout)


def snapshot(root):
    """Every entry under root (hidden ones too), with the bytes and mode of its files and the target of its links."""
    out = {}
    root = str(root)
    if os.path.islink(root) or not os.path.isdir(root):
        return {".": ("link", os.readlink(root)) if os.path.islink(root) else ("file", open(root, "rb").read())}
    for dirpath, dirnames, filenames in os.walk(root):
        for n in dirnames + filenames:
            p = os.path.join(dirpath, n)
            rel = os.path.relpath(p, root)
            st = os.lstat(p)
            if stat.S_ISLNK(st.st_mode):
                out[rel] = ("link", os.readlink(p))
            elif stat.S_ISDIR(st.st_mode):
                out[rel] = ("dir", stat.S_IMODE(st.st_mode))
            elif stat.S_ISREG(st.st_mode):
                with open(p, "rb") as f:
                    out[rel] = ("file", f.read(), stat.S_IMODE(st.st_mode))
            else:
                out[rel] = ("other",)
    return out


def manifest(d):
    with open(os.path.join(str(d), "quadtrack.json"), encoding="utf-8") as f:
        return json.load(f)


def listing(m):
    return {"files": m["files"], "dirs": m["dirs"]}


def refused(r, *names):
    """Exit 2, one line on stderr naming each of `names`, no traceback."""
    assert r.returncode == 2, (r.returncode, r.stdout, r.stderr)
    assert "Traceback" not in r.stderr, r.stderr
    assert len(r.stderr.strip().splitlines()) == 1, r.stderr
    for n in names:
        assert str(n) in r.stderr, (n, r.stderr)


def marked_png(extra=b""):
    """A valid 1×1 PNG with quadtrack's mark and the seal's placeholder in its "Software" text, as
    safeio.savefig writes it before the binary seals it."""
    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)
    ihdr = struct.pack(">IIBBBBB", 1, 1, 8, 2, 0, 0, 0)
    text = f"Software\0quadtrack ({safeio.PROVENANCE} {safeio.SEAL_PLACEHOLDER})".encode() + extra
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"tEXt", text)
            + chunk(b"IDAT", zlib.compress(b"\0\xff\x00\x00")) + chunk(b"IEND", b""))


def sealed_png(path, extra=b""):
    """marked_png sealed by the binary at `path` (as a figure quadtrack drew)."""
    safeio.write_marked(str(path), marked_png(extra))
    return path


def fnv1a64(data):
    """FNV-1a 64 as 16 hex digits, written from its definition (the oracle of the binary's listing)."""
    h = 0xcbf29ce484222325
    for b in data:
        h = ((h ^ b) * 0x100000001b3) & 0xFFFFFFFFFFFFFFFF
    return f"{h:016x}"


def tree(d):
    """Every regular file below d with its hash, every folder (the manifest at the top left out)."""
    files, dirs = {}, []
    for root, dnames, fnames in os.walk(d):
        for n in dnames:
            dirs.append(os.path.relpath(os.path.join(root, n), d))
        for n in fnames:
            rel = os.path.relpath(os.path.join(root, n), d)
            if rel != "quadtrack.json":
                with open(os.path.join(root, n), "rb") as f:
                    files[rel] = fnv1a64(f.read())
    return {"files": files, "dirs": sorted(dirs)}


def publish_example(target, with_run=True):
    """A folder published by publish_dir: a run the binary wrote, a JSON file, and nested folders."""
    stage = safeio.make_staging(str(target))
    if with_run:
        run_into(os.path.join(stage, "run0"))
    with open(os.path.join(stage, "data.json"), "w") as f:
        json.dump({"n": 1}, f)
    os.makedirs(os.path.join(stage, "sub", "deeper"))
    os.makedirs(os.path.join(stage, "empty"))
    with open(os.path.join(stage, "sub", "deeper", "notes.txt"), "w") as f:
        f.write("x\n")
    safeio.publish_dir(stage, str(target), "test publish")
    assert not os.path.exists(stage)
    return str(target)


# --- (a) the listing the binary writes -------------------------------------------------------------------

def test_fnv_oracle_matches_the_published_test_vectors():
    assert fnv1a64(b"") == "cbf29ce484222325" and fnv1a64(b"hello") == "a430d84680aabd0b"


@needs_bin
def test_a_published_folder_lists_every_file_with_its_hash_and_nothing_else(tmp_path):
    target = publish_example(tmp_path / "out")
    m = manifest(target)
    assert listing(m) == tree(target)
    # A nested run keeps the manifest the binary wrote for it, re-listed with its own files.
    assert listing(manifest(os.path.join(target, "run0"))) == tree(os.path.join(target, "run0"))


# --- (b) what publish_dir makes, the binary replaces; once a user adds to it, both refuse -----------------

@needs_bin
def test_a_published_folder_is_a_result_the_binary_may_replace(tmp_path):
    target = publish_example(tmp_path / "out")
    m = manifest(target)
    _, release, describe = quadtrack("--version").stdout.split()  # quadtrack 0.2.0 (0.2.0-12-gabc1234)
    assert m["complete"] is True and m["command"] == "test publish"
    assert m["quadtrack"]["version"] == release and m["quadtrack"]["describe"] == describe.strip("()")
    assert re.fullmatch(r"\d{4}-\d\d-\d\dT\d\d:\d\d:\d\dZ", m["created_utc"])
    assert "run0/quadtrack.json" in m["files"] and "data.json" in m["files"]
    assert m["dirs"] == ["empty", "run0", "sub", "sub/deeper"]
    assert listing(m) == tree(target)
    assert safeio.dir_refusal(target) is None
    # The run inside keeps the manifest the binary wrote: a result of its own.
    assert manifest(os.path.join(target, "run0"))["command"] == "run"
    assert sorted(os.listdir(tmp_path)) == ["out"]  # no staging, no old copy
    assert stat.S_IMODE(os.lstat(target).st_mode) == 0o777 & ~safeio._umask()  # private only while it was built
    run_into(target)
    assert manifest(target)["command"] == "run" and not os.path.exists(os.path.join(target, "data.json"))


@needs_bin
def test_a_folder_of_published_results_is_replaceable_by_both_until_a_user_file_is_added(tmp_path):
    parent = tmp_path / "results"
    parent.mkdir()
    publish_example(parent / "a")
    publish_example(parent / "b", with_run=False)
    assert safeio.dir_refusal(str(parent)) is None
    (parent / "mine.txt").write_text("mine\n")
    before = snapshot(parent)
    why = safeio.dir_refusal(str(parent))
    assert why and "mine.txt" in why and why.endswith(ADVICE)
    refused(quadtrack("run", HOVER, "--no-log", "--set", "duration_s=1", "--out", str(parent)), "mine.txt")
    assert snapshot(parent) == before
    os.remove(parent / "mine.txt")
    run_into(parent)


TAMPERINGS = {
    "a file added at the top": lambda t: open(os.path.join(t, "mine.txt"), "w").write("mine\n"),
    "a file added in the nested run": lambda t: open(os.path.join(t, "run0", "notes.md"), "w").write("mine\n"),
    "a file added in a nested folder": lambda t: open(os.path.join(t, "sub", "deeper", "mine"), "w").write("x"),
    "a listed file edited": lambda t: open(os.path.join(t, "data.json"), "a").write(" "),
    "a nested run's file edited": lambda t: open(os.path.join(t, "run0", "metrics.json"), "a").write(" "),
    "a folder added": lambda t: os.mkdir(os.path.join(t, "sub", "mine")),
    "a symbolic link added": lambda t: os.symlink("/etc/passwd", os.path.join(t, "empty", "link")),
    "a FIFO added": lambda t: os.mkfifo(os.path.join(t, "fifo")),
    "a folder replaced by a file": lambda t: (os.rmdir(os.path.join(t, "empty")),
                                              open(os.path.join(t, "empty"), "w").write("")),
}


@needs_bin
@pytest.mark.parametrize("how", sorted(TAMPERINGS))
def test_a_user_change_in_a_published_folder_makes_both_refuse_it(tmp_path, how):
    target = publish_example(tmp_path / "out")
    TAMPERINGS[how](target)
    before = snapshot(target)
    why = safeio.dir_refusal(target)
    assert why and why.startswith(f"'{target}'") and why.endswith(ADVICE), why
    refused(quadtrack("run", HOVER, "--no-log", "--set", "duration_s=1", "--out", target))
    assert snapshot(target) == before
    # And publish_dir refuses it too, touching nothing (the caller removes its staging).
    stage = safeio.make_staging(target)
    with pytest.raises(safeio.NotOurs):
        safeio.publish_dir(stage, target, "test")
    assert snapshot(target) == before and os.path.isdir(stage)


@needs_bin
def test_a_listed_file_that_was_deleted_makes_the_result_no_less_quadtracks_in_both(tmp_path):
    # As rotor_cases.py does with each run's trajectory.csv: nothing of a user's is there to lose.
    target = publish_example(tmp_path / "out")
    os.remove(os.path.join(target, "run0", "metrics.json"))
    assert safeio.dir_refusal(target) is None
    run_into(target)


@needs_bin
def test_a_sealed_page_added_to_a_result_keeps_it_quadtracks_and_a_quoted_mark_does_not(tmp_path):
    # `quadtrack view DIR` writes DIR/view.html and `view ... --out results/report.html` a page beside the
    # results: both are sealed, so the folder stays quadtrack's. A page that quotes the mark is a user's.
    out = tmp_path / "results" / "run"
    run_into(out)
    seal = safeio.SEAL_PLACEHOLDER
    safeio.write_marked(str(out / "view.html"), f'<!DOCTYPE html><meta name=generator content="{safeio.PROVENANCE} view {seal}">\n')
    safeio.write_marked(str(tmp_path / "results" / "report.html"), f"<!-- {safeio.PROVENANCE} view {seal} -->\n")
    assert safeio.dir_refusal(str(out)) is None and safeio.dir_refusal(tmp_path / "results") is None
    run_into(out)
    run_into(tmp_path / "results")
    run_into(out)
    (out / "mine.html").write_text(f"<p>my notes on the page {safeio.PROVENANCE} view made</p>\n")
    assert safeio.dir_refusal(str(out))
    refused(quadtrack("run", HOVER, "--no-log", "--out", str(out)), "mine.html")


# --- (c) publish_dir and stage never take what is not quadtrack's ------------------------------------------

def user_folder(path):
    os.makedirs(path)
    with open(os.path.join(path, "thesis.tex"), "w") as f:
        f.write("my work\n")
    os.makedirs(os.path.join(path, "data"))
    with open(os.path.join(path, "data", "a.csv"), "w") as f:
        f.write("1,2\n")
    return str(path)


def staged(target):
    stage = safeio.make_staging(target)
    with open(os.path.join(stage, "out.json"), "w") as f:
        f.write("{}\n")
    return stage


@pytest.mark.parametrize("what", ["a user's folder", "a symbolic link to a user's folder", "a file", "a dangling symbolic link",
                                  "a result with a user file", "a folder with a user's empty folder"])
def test_publish_dir_refuses_what_is_not_quadtracks_and_leaves_it_byte_identical(tmp_path, what):
    target = str(tmp_path / "out")
    victim = user_folder(str(tmp_path / "victim"))
    if what == "a user's folder":
        user_folder(target)
    elif what == "a symbolic link to a user's folder":
        os.symlink(victim, target)
    elif what == "a file":
        with open(target, "w") as f:
            f.write("mine\n")
    elif what == "a dangling symbolic link":
        os.symlink(str(tmp_path / "nowhere"), target)
    elif what == "a result with a user file":
        stage = staged(target)
        safeio.publish_dir(stage, target, "test")
        with open(os.path.join(target, "mine.txt"), "w") as f:
            f.write("mine\n")
    else:
        os.makedirs(os.path.join(target, "mine"))
    before, victim_before = snapshot(tmp_path), snapshot(victim)
    # The stage command refuses first, making no staging folder.
    refused(safeio_cli("stage", target), target, ADVICE)
    assert snapshot(tmp_path) == before
    # publish_dir refuses at its last check, as when the target changed while the work ran.
    stage = staged(target)
    with pytest.raises(safeio.NotOurs) as e:
        safeio.publish_dir(stage, target, "test")
    assert target in str(e.value)
    safeio._remove(stage)
    assert snapshot(tmp_path) == before and snapshot(victim) == victim_before
    assert sorted(os.listdir(tmp_path)) == sorted(["out", "victim"])


def test_publish_dir_takes_only_a_staging_folder_made_for_its_target(tmp_path):
    target = str(tmp_path / "out")
    mine = user_folder(str(tmp_path / "mine"))
    other = safeio.make_staging(str(tmp_path / "other"))
    elsewhere = tmp_path / "sub"
    elsewhere.mkdir()
    away = safeio.make_staging(str(elsewhere / "out"))
    before = snapshot(tmp_path)
    for not_its in (mine, other, away, target):
        with pytest.raises(safeio.BadInput):
            safeio.publish_dir(not_its, target, "test")
        refused(safeio_cli("publish", not_its, target, "test"))
    assert snapshot(tmp_path) == before


def test_make_staging_is_a_fresh_private_folder_beside_the_target(tmp_path):
    target = str(tmp_path / "deep" / "er" / "out")
    a, b = safeio.make_staging(target), safeio.make_staging(target)
    assert a != b and os.path.dirname(a) == os.path.dirname(b) == os.path.dirname(target)
    for s in (a, b):
        assert os.path.basename(s).startswith(".out.partial-script-") and os.listdir(s) == []
        assert stat.S_IMODE(os.lstat(s).st_mode) == 0o700
    r = safeio_cli("stage", str(tmp_path / "x"))
    assert r.returncode == 0 and os.path.isdir(r.stdout.strip()), r.stderr
    assert os.path.basename(r.stdout.strip()).startswith(".x.partial-script-")


def test_publish_dir_replaces_its_own_result_and_leaves_nothing_beside_it(tmp_path):
    target = str(tmp_path / "out")
    for n in range(3):
        stage = staged(target)
        with open(os.path.join(stage, f"round{n}.txt"), "w") as f:
            f.write(str(n))
        assert safeio_cli("publish", stage, target, "test").returncode == 0
        assert sorted(os.listdir(target)) == ["out.json", "quadtrack.json", f"round{n}.txt"]
        assert sorted(os.listdir(tmp_path)) == ["out"]
    # An empty folder and a folder of results are replaced too.
    for t in ("empty", "results"):
        os.makedirs(tmp_path / t)
    stage = staged(str(tmp_path / "results" / "inner"))
    safeio.publish_dir(stage, str(tmp_path / "results" / "inner"), "test")
    for t in ("empty", "results"):
        stage = staged(str(tmp_path / t))
        safeio.publish_dir(stage, str(tmp_path / t) + "/", "test")
    assert sorted(os.listdir(tmp_path / "empty")) == ["out.json", "quadtrack.json"]
    # The result inside the folder of results is not the new one's: it is kept, moved into it.
    assert sorted(os.listdir(tmp_path / "results")) == ["inner", "out.json", "quadtrack.json"]
    assert sorted(os.listdir(tmp_path)) == ["empty", "out", "results"]


# --- (d) safeio.py copy ---------------------------------------------------------------------------------

def test_copy_writes_the_bytes_and_replaces_only_a_marked_file(tmp_path):
    src = sealed_png(tmp_path / "src.png", b" 1")
    dst_dir = tmp_path / "figs"
    dst_dir.mkdir()
    dst = dst_dir / "fig.png"
    assert safeio_cli("copy", src, dst).returncode == 0
    assert dst.read_bytes() == src.read_bytes() and not dst.is_symlink()
    assert stat.S_IMODE(os.stat(dst).st_mode) == 0o666 & ~safeio._umask()
    os.remove(src)
    sealed_png(src, b" 2")
    assert safeio_cli("copy", src, dst).returncode == 0  # a sealed file is replaced
    assert dst.read_bytes() == src.read_bytes()
    assert sorted(os.listdir(dst_dir)) == ["fig.png"]


@pytest.mark.parametrize("what", ["an unmarked file", "a symbolic link to a user's file", "a dangling link",
                                  "a directory", "a missing folder", "a trailing slash"])
def test_copy_refuses_what_is_not_quadtracks_and_touches_nothing(tmp_path, what):
    src = sealed_png(tmp_path / "src.png")
    victim = tmp_path / "victim.png"
    victim.write_bytes(b"\x89PNG\r\n\x1a\nthe user's own picture")
    d = tmp_path / "figs"
    d.mkdir()
    dst = d / "fig.png"
    if what == "an unmarked file":
        dst.write_bytes(victim.read_bytes())
    elif what == "a symbolic link to a user's file":
        os.symlink(victim, dst)
    elif what == "a dangling link":
        os.symlink(tmp_path / "nowhere.png", dst)
    elif what == "a directory":
        dst.mkdir()
    elif what == "a missing folder":
        dst = tmp_path / "nofolder" / "fig.png"
    else:
        dst = str(d / "fig.png") + "/"
    before = snapshot(tmp_path)
    refused(safeio_cli("copy", src, dst))
    assert snapshot(tmp_path) == before


def test_copy_refuses_an_unmarked_source_whose_copy_could_never_be_replaced(tmp_path):
    src = tmp_path / "src.png"
    src.write_bytes(marked_png())  # the mark's words and an unsealed placeholder: not a file quadtrack sealed
    before = snapshot(tmp_path)
    refused(safeio_cli("copy", src, tmp_path / "fig.png"), "not a file quadtrack sealed")
    refused(safeio_cli("copy", tmp_path / "missing.png", tmp_path / "fig.png"), "missing.png")
    assert snapshot(tmp_path) == before


def test_copy_never_follows_a_link_planted_at_a_temporary_name(tmp_path):
    src = sealed_png(tmp_path / "src.png", b" new")
    victim = tmp_path / "victim"
    victim.write_bytes(b"the user's file")
    d = tmp_path / "figs"
    d.mkdir()
    dst = d / "fig.png"
    sealed_png(dst, b" old")
    planted = [".fig.png.tmp", ".fig.png.tmp-", "fig.png.tmp", ".fig.png.partial", "fig.png~", ".fig.png.swp",
               "fig.png.new", ".fig.png.tmp-XXXXXXXX", ".#fig.png"]
    for name in planted:
        os.symlink(victim, d / name)
    for _ in range(5):
        assert safeio_cli("copy", src, dst).returncode == 0
    assert victim.read_bytes() == b"the user's file"
    assert dst.read_bytes() == src.read_bytes() and not dst.is_symlink()
    assert sorted(os.listdir(d)) == sorted(planted + ["fig.png"])
    assert all(os.readlink(d / n) == str(victim) for n in planted)


def test_check_passes_nothing_and_marked_files_and_refuses_the_rest(tmp_path):
    marked = tmp_path / "page.md"
    safeio.write_marked(str(marked), f"<!-- {safeio.PROVENANCE} {safeio.SEAL_PLACEHOLDER} -->\n# page\n")
    mine = tmp_path / "mine.md"
    mine.write_text("# my page\n")
    assert safeio_cli("check", marked, tmp_path / "absent.md").returncode == 0
    refused(safeio_cli("check", marked, mine), "mine.md")
    os.symlink(marked, tmp_path / "link.md")
    refused(safeio_cli("check", tmp_path / "link.md"), "symbolic link")


@pytest.mark.parametrize("args", [[], ["stage"], ["publish", "a", "b"], ["copy", "a"], ["check"], ["frobnicate", "x"]])
def test_the_command_line_answers_a_usage_error_with_exit_2_and_one_line(args):
    refused(safeio_cli(*args), "usage: safeio.py")


# --- (e) the scripts' pattern: stage first, a trap, publish at the end -------------------------------------

STAND_IN = r"""#!/usr/bin/env bash
# The pattern of scripts/constrained_mpc.sh, rotor_flight.sh and robustness.sh, line for line, around a
# middle step chosen by $2.
set -euo pipefail
out="$1"
mode="$2"
py=/usr/bin/python3
safeio="$SAFEIO"
"$py" "$safeio" check "$out.page.md"
stage=$("$py" "$safeio" stage "$out")
trap 'rm -rf -- "$stage"' EXIT
trap 'exit 130' INT
trap 'exit 143' TERM
trap 'exit 129' HUP
touch "$out.work-started"
"$QUADTRACK_BIN" run "$HOVER" --no-log --set duration_s=1 --out "$stage/run0" >/dev/null
echo '{"mode": "'"$mode"'"}' > "$stage/data.json"
case "$mode" in
  fail) false ;;
  wait) echo "$stage" > "$out.staging"; while [ ! -e "$out.go" ]; do sleep 0.05; done ;;
esac
"$py" "$safeio" publish "$stage" "$out" "stand-in $mode"
trap - EXIT
echo "published"
"""


@pytest.fixture
def stand_in(tmp_path):
    script = tmp_path.parent / f"{tmp_path.name}_stand_in.sh"  # outside tmp_path, whose contents the tests compare
    script.write_text(STAND_IN)
    env = {**os.environ, "SAFEIO": SAFEIO, "QUADTRACK_BIN": BIN, "HOVER": HOVER}

    def start(out, mode, **kw):
        return subprocess.Popen(["bash", str(script), str(out), mode], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                text=True, env=env, start_new_session=True, **kw)

    def run(out, mode):
        p = start(out, mode)
        stdout, stderr = p.communicate(timeout=120)
        return subprocess.CompletedProcess(p.args, p.returncode, stdout, stderr)

    return start, run


def clean_work_marks(tmp_path):
    for n in os.listdir(tmp_path):
        if n.endswith((".work-started", ".staging", ".go")):
            os.remove(tmp_path / n)


@needs_bin
def test_the_pattern_publishes_a_result_both_sides_own_and_replaces_its_own(tmp_path, stand_in):
    _, run = stand_in
    out = tmp_path / "out"
    for n in range(2):
        r = run(out, "ok")
        assert r.returncode == 0 and "published" in r.stdout, r.stderr
        m = manifest(out)
        assert m["command"] == "stand-in ok" and listing(m) == tree(out)
        assert safeio.dir_refusal(str(out)) is None
        clean_work_marks(tmp_path)
        assert sorted(os.listdir(tmp_path)) == ["out"]
    run_into(out)  # and the binary replaces it


@needs_bin
def test_a_failing_step_removes_the_staging_and_leaves_the_target_untouched(tmp_path, stand_in):
    _, run = stand_in
    out = tmp_path / "out"
    assert run(out, "ok").returncode == 0
    clean_work_marks(tmp_path)
    before = snapshot(tmp_path)
    r = run(out, "fail")
    assert r.returncode == 1, r.stderr
    assert os.path.exists(tmp_path / "out.work-started")
    clean_work_marks(tmp_path)
    assert snapshot(tmp_path) == before  # no staging left, the previous result as it was
    # Into nothing: nothing is left either.
    r = run(tmp_path / "new", "fail")
    assert r.returncode == 1
    clean_work_marks(tmp_path)
    assert snapshot(tmp_path) == before


@needs_bin
@pytest.mark.parametrize("sig,code", [(signal.SIGTERM, 143), (signal.SIGINT, 130), (signal.SIGHUP, 129)])
def test_an_interrupt_removes_the_staging_and_leaves_the_target_untouched(tmp_path, stand_in, sig, code):
    start, run = stand_in
    out = tmp_path / "out"
    assert run(out, "ok").returncode == 0
    clean_work_marks(tmp_path)
    before = snapshot(tmp_path)
    p = start(out, "wait")
    deadline = time.time() + 60
    while not os.path.exists(tmp_path / "out.staging") and time.time() < deadline:
        time.sleep(0.05)
    stage = (tmp_path / "out.staging").read_text().strip()
    assert os.path.isdir(stage)
    time.sleep(0.1)
    os.killpg(p.pid, sig)  # as a terminal's Ctrl-C or a scheduler does: the whole process group
    p.communicate(timeout=60)
    assert p.returncode == code
    assert not os.path.exists(stage)
    clean_work_marks(tmp_path)
    assert snapshot(tmp_path) == before


@needs_bin
@pytest.mark.parametrize("what", ["a user's folder", "a symbolic link", "a file", "a user's page"])
def test_a_target_that_is_not_quadtracks_is_refused_before_any_work(tmp_path, stand_in, what):
    _, run = stand_in
    out = tmp_path / "out"
    victim = user_folder(str(tmp_path / "victim"))
    if what == "a user's folder":
        user_folder(str(out))
    elif what == "a symbolic link":
        os.symlink(victim, out)
    elif what == "a file":
        out.write_text("mine\n")
    else:
        (tmp_path / "out.page.md").write_text("# my page\n")
    before = snapshot(tmp_path)
    r = run(out, "ok")
    refused(r)
    assert not os.path.exists(tmp_path / "out.work-started")
    assert snapshot(tmp_path) == before


@needs_bin
def test_a_user_file_added_while_the_work_runs_is_kept_and_the_publish_refused(tmp_path, stand_in):
    start, run = stand_in
    out = tmp_path / "out"
    assert run(out, "ok").returncode == 0
    clean_work_marks(tmp_path)
    p = start(out, "wait")
    deadline = time.time() + 60
    while not os.path.exists(tmp_path / "out.staging") and time.time() < deadline:
        time.sleep(0.05)
    (out / "mine.txt").write_text("added while the script ran\n")
    before = snapshot(out)
    (tmp_path / "out.go").write_text("")
    stdout, stderr = p.communicate(timeout=60)
    assert p.returncode == 2 and "mine.txt" in stderr and "changed while the command ran" in stderr, stderr
    assert snapshot(out) == before
    clean_work_marks(tmp_path)
    assert sorted(os.listdir(tmp_path)) == ["out"]


@pytest.mark.parametrize("name", SCRIPTS)
def test_the_real_scripts_follow_the_pattern(name):
    path = os.path.join(SRC, "scripts", name)
    text = open(path, encoding="utf-8").read()
    assert subprocess.run(["bash", "-n", path], capture_output=True).returncode == 0
    lines = text.splitlines()
    code = [ln for ln in lines if not ln.lstrip().startswith("#")]
    pattern = ['stage=$("$py" tools/safeio.py stage "$out")', "trap 'rm -rf -- \"$stage\"' EXIT",
               "trap 'exit 130' INT", "trap 'exit 143' TERM", "trap 'exit 129' HUP"]
    at = code.index(pattern[0])
    assert code[at:at + len(pattern)] == pattern
    publish = [k for k, ln in enumerate(code) if ln.startswith('"$py" tools/safeio.py publish "$stage" "$out" ')]
    assert len(publish) == 1 and code[publish[0] + 1] == "trap - EXIT"
    check = [k for k, ln in enumerate(code) if ln.startswith('"$py" tools/safeio.py check ')]
    assert check and check[0] < at  # the pages (and figures) are checked before the staging is made
    # Nothing else removes, moves or copies: the only rm is the trap's, of the private staging folder.
    for ln in code:
        assert not re.search(r"(^|[;&|(]\s*|\s)(rm|mv|cp)\s", ln) or ln == pattern[1], ln
    # Every quadtrack or tool output between the staging and the publish goes into the staging.
    for ln in code[at + len(pattern):publish[0]]:
        if "--out" in ln:
            assert '--out "$stage/' in ln, ln
