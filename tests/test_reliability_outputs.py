"""The output folder as one transaction (pipeline/core/outputs.py): the checks before anything
is written, paths that must stay inside the folder, processes killed at every stage of a
commit (the folder is then the complete old or the complete new set), and the lock between
concurrent runs."""

import hashlib
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from pipeline.cli import main
from pipeline.core import outputs
from pipeline.core.errors import PdwError
from pipeline.core.outputs import (KILL_ENV, LOCK_TIMEOUT_ENV, MARKER, MARKER_TEXT, PAUSE_ENV,
                                   OutputSet, check_output_dir, lock_path)

REPO = Path(__file__).resolve().parents[1]
STAGES = ["locked", "cleaned", "file-1", "file-2", "staged", "swapped", "done"]


def snapshot(folder: Path) -> dict[str, str]:
    """relative path -> sha256 of every file under ``folder`` (symbolic links by target)."""
    out = {}
    for p in sorted(folder.rglob("*")):
        if p.is_symlink():
            out[p.relative_to(folder).as_posix()] = "-> " + os.readlink(p)
        elif p.is_file():
            out[p.relative_to(folder).as_posix()] = hashlib.sha256(p.read_bytes()).hexdigest()
    return out


def leftovers(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.parent.iterdir()
                  if p.name.startswith(f".{folder.name}.pdw-") and p != lock_path(folder))


def commit(root, files, owns=()):
    st = OutputSet(root, owns)
    for rel, data in files.items():
        st.put_bytes(rel, data)
    return st.commit()


# --------------------------------------------------------------------------- targets
def test_commit_into_a_new_folder_adds_the_marker_and_a_sibling_lock(tmp_path):
    out = tmp_path / "a" / "out"
    r = commit(out, {"x.txt": b"x", "sub/y.bin": b"y"})
    assert r.changed == ("sub/y.bin", "x.txt") and r.removed == ()
    assert (out / MARKER).read_text() == MARKER_TEXT
    assert snapshot(out).keys() == {MARKER, "x.txt", "sub/y.bin"}
    assert lock_path(out) == tmp_path / "a" / ".out.pdw-lock" and lock_path(out).is_file()
    assert leftovers(out) == []


def test_commit_into_an_empty_folder(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    commit(out, {"x.txt": b"x"})
    assert (out / "x.txt").read_bytes() == b"x" and (out / MARKER).is_file()


def test_unchanged_files_keep_inode_and_mtime_changed_ones_are_replaced(tmp_path):
    out = tmp_path / "out"
    commit(out, {"same.txt": b"same", "kept.txt": b"kept", "edit.txt": b"old"})
    before = {n: (out / n).stat() for n in ("same.txt", "kept.txt", "edit.txt")}
    time.sleep(0.01)
    r = commit(out, {"same.txt": b"same", "edit.txt": b"new"})
    assert r.changed == ("edit.txt",)
    for n in ("same.txt", "kept.txt"):   # put with equal bytes, and not put at all
        st = (out / n).stat()
        assert (st.st_ino, st.st_mtime_ns) == (before[n].st_ino, before[n].st_mtime_ns), n
    assert (out / "edit.txt").read_bytes() == b"new"
    assert (out / "edit.txt").stat().st_ino != before["edit.txt"].st_ino


def test_nothing_changed_means_no_swap(tmp_path):
    out = tmp_path / "out"
    commit(out, {"x.txt": b"x"})
    ino = out.stat().st_ino
    r = commit(out, {"x.txt": b"x"})
    assert r.changed == () and out.stat().st_ino == ino


def test_unmarked_non_empty_folder_is_refused_before_writing(tmp_path):
    out = tmp_path / "home"
    out.mkdir()
    (out / "thesis.tex").write_text("precious")
    with pytest.raises(PdwError, match="not a pdw output folder"):
        check_output_dir(out)
    with pytest.raises(PdwError, match="not a pdw output folder"):
        commit(out, {"x.txt": b"x"})
    assert snapshot(out) == {"thesis.tex": hashlib.sha256(b"precious").hexdigest()}


def test_legacy_generated_layout_is_accepted_once_and_gets_the_marker(tmp_path):
    out = tmp_path / "gen"
    (out / "stl").mkdir(parents=True)
    (out / "massprops.json").write_text("{}\n")
    (out / "stl" / "a.stl").write_bytes(b"a")
    (out / ".tmp.params.yaml.x1").write_text("torn")    # leftover of the former writer
    r = commit(out, {"params.yaml": b"p"})
    assert r.changed == ("params.yaml",)
    assert snapshot(out).keys() == {MARKER, "massprops.json", "params.yaml", "stl/a.stl"}


def test_the_committed_generated_folder_is_marked():
    assert (REPO / "generated" / MARKER).read_text() == MARKER_TEXT
    assert check_output_dir(REPO / "generated") == (REPO / "generated").resolve()


@pytest.mark.parametrize("where", ["out", "parent"])
def test_a_file_as_output_folder_is_refused(tmp_path, where):
    f = tmp_path / "f"
    f.write_text("file")
    out = f if where == "out" else f / "out"
    with pytest.raises(PdwError, match="is a file"):
        check_output_dir(out)
    with pytest.raises(PdwError, match="is a file"):
        commit(out, {"x.txt": b"x"})
    assert f.read_text() == "file"


def test_a_file_where_a_folder_must_go_changes_nothing(tmp_path):
    out = tmp_path / "out"
    commit(out, {"massprops.json": b"old", "stl": b"a file named stl"})
    old = snapshot(out)
    with pytest.raises(PdwError, match="is a file where"):
        check_output_dir(out)
    with pytest.raises(PdwError, match="stl is a file where"):
        commit(out, {"massprops.json": b"new", "stl/a.stl": b"a"})
    assert snapshot(out) == old and leftovers(out) == []
    other = tmp_path / "other"
    commit(other, {"sub": b"file"})
    old = snapshot(other)
    with pytest.raises(PdwError, match="sub is a file where a folder must go"):
        commit(other, {"new.txt": b"n", "sub/deeper/x": b"x"})
    assert snapshot(other) == old


def test_an_owned_folder_loses_the_files_not_put(tmp_path):
    out = tmp_path / "out"
    commit(out, {"stl/a.stl": b"a", "stl/b.stl": b"b", "keep.json": b"k"}, owns=["stl"])
    r = commit(out, {"stl/a.stl": b"a2"}, owns=["stl"])
    assert r.changed == ("stl/a.stl",) and r.removed == ("stl/b.stl",)
    assert snapshot(out).keys() == {MARKER, "keep.json", "stl/a.stl"}
    r = commit(out, {"keep.json": b"k"}, owns=["elsewhere"])   # an owned folder never written
    assert r.changed == () and r.removed == ()


# --------------------------------------------------------------------------- paths
@pytest.mark.parametrize("rel", ["../x", "a/../../x", "/etc/x", "", ".", "a//b/../.."])
def test_paths_that_leave_the_folder_are_refused(tmp_path, rel):
    with pytest.raises(PdwError, match="does not lie inside"):
        OutputSet(tmp_path / "out").put_bytes(rel, b"x")


def test_a_symlink_pointing_out_of_the_folder_is_refused(tmp_path):
    outside = tmp_path / "outside"
    outside.mkdir()
    out = tmp_path / "out"
    commit(out, {"x": b"x"})
    (out / "stl").symlink_to(outside)
    with pytest.raises(PdwError, match="symbolic link"):
        commit(out, {"stl/pwned.stl": b"p"})
    assert list(outside.iterdir()) == [] and not (tmp_path / "pwned.stl").exists()


def test_a_subfolder_of_a_marked_folder_is_one_transaction_with_it(tmp_path):
    gen = tmp_path / "gen"
    commit(gen, {"massprops.json": b"m"})
    r = commit(gen / "maps", {"maps.json": b"{}", "d.png": b"png"})
    assert r.changed == ("d.png", "maps.json")
    assert r.changed_paths == [gen / "maps" / "d.png", gen / "maps" / "maps.json"]
    assert snapshot(gen).keys() == {MARKER, "massprops.json", "maps/d.png", "maps/maps.json"}
    assert not (gen / "maps" / MARKER).exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == [".gen.pdw-lock", "gen"]


# --------------------------------------------------------------------------- leftovers
def test_leftovers_of_a_killed_run_are_removed(tmp_path):
    out = tmp_path / "out"
    commit(out, {"x": b"1"})
    (tmp_path / ".out.pdw-stage-99-1" / "half").mkdir(parents=True)
    (tmp_path / ".out.pdw-old-98").mkdir()
    commit(out, {"x": b"2"})
    assert leftovers(out) == [] and (out / "x").read_bytes() == b"2"


def test_the_old_folder_is_restored_when_a_run_died_between_the_two_renames(tmp_path):
    out = tmp_path / "out"
    commit(out, {"x": b"1", "y": b"1"})
    os.rename(out, tmp_path / ".out.pdw-old-77")
    (tmp_path / ".out.pdw-stage-77-1").mkdir()
    r = commit(out, {"x": b"2"})
    assert r.changed == ("x",)
    assert snapshot(out).keys() == {MARKER, "x", "y"} and leftovers(out) == []


def test_two_renames_when_the_exchange_is_unavailable(tmp_path, monkeypatch):
    monkeypatch.setattr(outputs, "exchange", lambda a, b: False)
    out = tmp_path / "out"
    commit(out, {"x": b"1"})
    commit(out, {"x": b"2"})
    assert (out / "x").read_bytes() == b"2" and leftovers(out) == []


def test_the_exchange_swaps_two_folders(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    a.mkdir()
    b.mkdir()
    (a / "in_a").touch()
    assert outputs.exchange(a, b) is True      # ext4/tmpfs on Linux support RENAME_EXCHANGE
    assert (b / "in_a").exists() and not (a / "in_a").exists()


# --------------------------------------------------------------------------- processes
SCRIPT = textwrap.dedent("""
    import sys
    from pipeline.core import outputs
    from pipeline.core.errors import PdwError
    out, tag = sys.argv[1], sys.argv[2]
    if len(sys.argv) > 3 and sys.argv[3] == "no-exchange":
        outputs.exchange = lambda a, b: False
    st = outputs.OutputSet(out, owns=["d"])
    for i in range(3):
        st.put_bytes(f"d/f{i}.txt", f"{tag} {i}".encode())
    st.put_bytes(f"d/only_{tag}.txt", tag.encode())
    try:
        st.commit()
    except PdwError as e:
        print(f"pdw: {e}", file=sys.stderr)
        sys.exit(2)
""")


def run_script(out, tag, *extra, env=None, wait=True):
    e = dict(os.environ, **(env or {}))
    p = subprocess.Popen([sys.executable, "-c", SCRIPT, str(out), tag, *extra], env=e,
                         cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if wait:
        p.stdout_text, p.stderr_text = p.communicate(timeout=60)
    return p


def expected_set(tag):
    files = {f"d/f{i}.txt": f"{tag} {i}".encode() for i in range(3)}
    files[f"d/only_{tag}.txt"] = tag.encode()
    files[MARKER] = MARKER_TEXT.encode()
    return {k: hashlib.sha256(v).hexdigest() for k, v in files.items()}


@pytest.mark.parametrize("mode", ["exchange", pytest.param("no-exchange", marks=pytest.mark.slow)])
def test_a_commit_killed_at_any_stage_leaves_the_old_or_the_new_set(tmp_path, mode):
    old, new = expected_set("old"), expected_set("new")
    stages = STAGES + (["old-moved"] if mode == "no-exchange" else [])
    for stage in stages:
        out = tmp_path / stage / "out"
        commit(out, {k: f"old {k[3]}".encode() for k in old if k.startswith("d/f")}
               | {"d/only_old.txt": b"old"}, owns=["d"])
        assert snapshot(out) == old
        p = run_script(out, "new", mode, env={KILL_ENV: stage})
        assert p.returncode == -signal.SIGKILL, (stage, p.stderr_text)
        if out.exists():
            assert snapshot(out) in (old, new), stage
        else:   # only between the two renames of the fallback: restored by the next run
            assert stage == "old-moved"
        # the next run takes over the lock at once and cleans the leftovers
        p = run_script(out, "new", mode)
        assert p.returncode == 0, p.stderr_text
        assert "taking over a stale lock of pid" in p.stderr_text
        assert snapshot(out) == new and leftovers(out) == [], stage


def test_a_second_run_waits_for_the_first_and_one_complete_set_wins(tmp_path):
    out = tmp_path / "out"
    go = tmp_path / "go"
    a = run_script(out, "a", env={PAUSE_ENV: f"staged:{go}"}, wait=False)
    deadline = time.monotonic() + 30
    while not Path(f"{go}.reached").exists():
        assert a.poll() is None and time.monotonic() < deadline
        time.sleep(0.02)
    b_log = tmp_path / "b.err"
    with open(b_log, "w") as err:
        b = subprocess.Popen([sys.executable, "-c", SCRIPT, str(out), "b"], cwd=REPO,
                             stderr=err)
    while "waiting for" not in b_log.read_text():   # b waits for a's lock
        assert b.poll() is None and time.monotonic() < deadline + 30
        time.sleep(0.02)
    assert not out.exists()             # a is paused before its swap
    go.touch()
    a_out, a_err = a.communicate(timeout=60)
    b.wait(timeout=60)
    b_err = b_log.read_text()
    assert a.returncode == 0 and b.returncode == 0, (a_err, b_err)
    assert f"locked by pid {a.pid} on {socket.gethostname()}" in b_err
    assert b_err.count("waiting for") == 1
    assert snapshot(out) == expected_set("b")


def test_the_lock_timeout_names_the_holder(tmp_path):
    out = tmp_path / "out"
    go = tmp_path / "go"
    a = run_script(out, "a", env={PAUSE_ENV: f"locked:{go}"}, wait=False)
    deadline = time.monotonic() + 30
    while not Path(f"{go}.reached").exists():
        assert a.poll() is None and time.monotonic() < deadline
        time.sleep(0.02)
    try:
        b = run_script(out, "b", env={LOCK_TIMEOUT_ENV: "0.3"})
        assert b.returncode == 2
        assert f"is locked by pid {a.pid} on {socket.gethostname()}" in b.stderr_text
        assert "gave up after 0.3 s" in b.stderr_text and LOCK_TIMEOUT_ENV in b.stderr_text
    finally:
        go.touch()
        a.communicate(timeout=60)
    assert a.returncode == 0 and snapshot(out) == expected_set("a")


def test_a_stale_lock_file_of_a_dead_pid_is_taken_over(tmp_path, capsys):
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    out = tmp_path / "out"
    lock_path(out).write_text(json.dumps({"pid": dead.pid, "host": socket.gethostname(),
                                          "command": "pdw parts", "start": "then"}))
    commit(out, {"x": b"x"})
    assert f"taking over a stale lock of pid {dead.pid}" in capsys.readouterr().err
    assert lock_path(out).read_text() == ""   # released cleanly: emptied


def test_a_bad_lock_timeout_is_an_error(tmp_path, monkeypatch):
    monkeypatch.setenv(LOCK_TIMEOUT_ENV, "soon")
    with pytest.raises(PdwError, match=LOCK_TIMEOUT_ENV):
        outputs.lock_timeout_s()


def test_readers_share_the_lock_and_writers_wait_for_them(tmp_path):
    out = tmp_path / "out"
    commit(out, {"x": b"1"})
    with outputs.reading(out, out / "maps"):
        p = run_script(out, "w", env={LOCK_TIMEOUT_ENV: "0.3"})
        assert p.returncode == 2 and "is locked by" in p.stderr_text
        commit(out, {"x": b"2"})    # the same process may write while it reads
    assert (out / "x").read_bytes() == b"2"
    assert run_script(out, "w").returncode == 0


# --------------------------------------------------------------------------- pdw commands
PDW = "import sys; from pipeline.cli import main; sys.exit(main(sys.argv[1:]))"


def _pdw(*args, env=None, timeout=600):
    e = dict(os.environ, **(env or {}))
    return subprocess.run([sys.executable, "-c", PDW, *map(str, args)], env=e,
                          cwd=REPO, capture_output=True, text=True, timeout=timeout)


@pytest.fixture(scope="module")
def two_boms(tmp_path_factory):
    """The repository's BOM and a copy with one printed part longer (one STL, params.yaml
    and massprops.json change), and a part cache warm for both."""
    root = tmp_path_factory.mktemp("boms")
    edited = root / "edited"
    shutil.copytree(REPO / "bom", edited)
    p = edited / "printed.yaml"
    text = p.read_text()
    old = "params: {inner_diameter_mm: 4.0, length_mm: 21.0, outer_diameter_mm: 8.0}"
    assert text.count(old) == 1
    p.write_text(text.replace(old, old.replace("21.0", "22.0")))
    env = {"PDW_CACHE_DIR": str(root / "cache")}
    for bom in (REPO / "bom", edited):
        r = _pdw("parts", "--no-check", "--bom", bom, "--out", root / "warm", env=env)
        assert r.returncode == 0, r.stderr
    return REPO / "bom", edited, env


@pytest.mark.slow
@pytest.mark.parametrize("stage", ["cleaned", "file-1", "file-3", "staged", "swapped"])
def test_pdw_parts_killed_leaves_the_old_or_the_new_build(tmp_path, two_boms, stage):
    bom, edited, env = two_boms
    out = tmp_path / "gen"
    assert _pdw("parts", "--no-check", "--bom", edited, "--out", out, env=env).returncode == 0
    new = snapshot(out)
    shutil.rmtree(out)
    assert _pdw("parts", "--no-check", "--bom", bom, "--out", out, env=env).returncode == 0
    old = snapshot(out)
    changed = {k for k in old if old[k] != new.get(k)}
    assert {"params.yaml", "massprops.json", "stl/spacer_id4_l21.stl"} <= changed
    r = _pdw("parts", "--no-check", "--bom", edited, "--out", out, env=dict(env, **{KILL_ENV: stage}))
    assert r.returncode == -signal.SIGKILL, r.stderr
    assert snapshot(out) == (new if stage == "swapped" else old)
    r = _pdw("parts", "--no-check", "--bom", edited, "--out", out, env=env)
    assert r.returncode == 0, r.stderr
    assert snapshot(out) == new and leftovers(out) == []


def test_pdw_parts_refuses_a_bad_out_before_building(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr("pipeline.design.build.compute", None)   # must not get that far
    (tmp_path / "notes").mkdir()
    (tmp_path / "notes" / "todo.txt").write_text("x")
    assert main(["parts", "--out", str(tmp_path / "notes")]) == 2
    assert "not a pdw output folder" in capsys.readouterr().err
    assert sorted(p.name for p in (tmp_path / "notes").iterdir()) == ["todo.txt"]
    marked = tmp_path / "gen"
    commit(marked, {"stl": b"not a folder"})
    assert main(["parts", "--out", str(marked)]) == 2
    assert "is a file where pdw writes a folder" in capsys.readouterr().err
    assert (marked / "stl").read_bytes() == b"not a folder"


REPORT_SCRIPT = textwrap.dedent("""
    import sys
    from types import SimpleNamespace
    from pipeline.report import render
    from pipeline.report.sections import assembly
    out, tag = sys.argv[1], sys.argv[2]
    # the rendering is not under test here: a report of three known texts and the picture
    render.collect = lambda inputs: inputs
    render.render = lambda rep: rep
    rep = SimpleNamespace(html=f"<p>{tag}</p>", md=f"# {tag}", data={"values": {"tag": tag}},
                          figures={assembly.FIGURE: f"png {tag}".encode()})
    render.write_report(rep, out)
""")


@pytest.mark.slow
@pytest.mark.parametrize("stage", ["file-1", "file-2", "staged", "swapped"])
def test_write_report_killed_leaves_all_three_files_old_or_new(tmp_path, stage):
    """report.html, report.md, report_data.json and the assembly picture report.md shows
    (report_assembly.png) of `pdw report` are one set."""
    out = tmp_path / "gen"
    names = {"report.html", "report.md", "report_data.json", "report_assembly.png"}

    def run(tag, env=None):
        return subprocess.run([sys.executable, "-c", REPORT_SCRIPT, str(out), tag], cwd=REPO,
                              env=dict(os.environ, **(env or {})), capture_output=True,
                              text=True, timeout=120)

    assert run("old").returncode == 0
    commit(out, {"massprops.json": b"m"})          # a report beside other outputs
    old = snapshot(out)
    assert names <= old.keys()
    r = run("new", {KILL_ENV: stage})
    assert r.returncode == -signal.SIGKILL, r.stderr
    got = snapshot(out)
    if stage == "swapped":
        assert all(got[n] != old[n] for n in names) and got["massprops.json"] == old[
            "massprops.json"]
        assert (out / "report.md").read_text() == "# new"
    else:
        assert got == old
    assert run("new").returncode == 0 and leftovers(out) == []
    assert (out / "report.html").read_text() == "<p>new</p>"


@pytest.mark.slow
def test_pdw_report_killed_by_a_signal_mid_commit_leaves_the_old_report(tmp_path):
    """The real `pdw report`, paused after the second of its three files is written into the
    staging copy and sent SIGKILL there: all three files stay the old ones; the next run
    removes the leftovers and replaces all three."""
    out = tmp_path / "gen"
    args = ["report", "--out", out, "--no-gait", "--no-thumbnails", "--jobs", "1"]
    r = _pdw(*args, "--steps", "5")          # the settings line differs with --steps 6
    assert r.returncode == 0, r.stderr
    old = snapshot(out)
    go = tmp_path / "go"
    proc = subprocess.Popen([sys.executable, "-c", PDW, *map(str, args), "--steps", "6"],
                            cwd=REPO, env=dict(os.environ, **{PAUSE_ENV: f"file-2:{go}"}),
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 900
        while not Path(f"{go}.reached").exists():
            assert proc.poll() is None, "pdw report ended before its commit"
            assert time.monotonic() < deadline
            time.sleep(0.2)
        assert leftovers(out)                 # the staging copy is there, half-written
    finally:
        proc.kill()
        proc.wait()
    assert snapshot(out) == old
    r = _pdw(*args, "--steps", "6")
    assert r.returncode == 0, r.stderr
    new = snapshot(out)
    assert leftovers(out) == []
    assert all(new[n] != old[n] for n in ("report.html", "report.md"))   # its settings line
