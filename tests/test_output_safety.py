"""Nothing the user owns is ever deleted: names, foreign folders, the swap under kills and races, full disks.

Issue 10 ("Nothing the user owns is ever deleted") and the umask item of issue 9. The swap is killed
deterministically: a child process replaces ``os.rename`` by one that SIGKILLs the process right
after its n-th rename, so every point between the renames is hit exactly, not by chance.
"""

from __future__ import annotations

import errno
import json
import os
import shutil
import signal
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import pytest

from vsopt.cli import main

ROOT = Path(__file__).resolve().parents[1]
BASELINE = ROOT / "configs" / "baseline.yaml"


def owner(kind="run", source="/nowhere/a.yaml", digest="aaaa", name="res"):
    from vsopt.report.output import Owner

    return Owner(kind, source, digest, name)


def write(target, text, who=None, keep=None, force=False, files=("a.txt", "b.txt")):
    """A results folder whose every file holds ``text`` (so a mixed folder shows)."""
    from vsopt.report.output import OTHER_COMMANDS, atomic_directory

    with atomic_directory(target, who or owner(), force, OTHER_COMMANDS if keep is None else keep) as tmp:
        for f in files:
            (tmp / f).write_text(text)


def debris(parent: Path) -> list[str]:
    """vsopt's temporaries left beside or inside a folder (the lock file is meant to stay)."""
    return sorted(
        str(p.relative_to(parent))
        for p in parent.rglob(".*")
        if "vsopt-" in p.name and p.name != ".vsopt-output" and not p.name.endswith("vsopt-lock")
    )


def config_named(tmp_path: Path, name, filename="c.yaml", **replace) -> Path:
    text = BASELINE.read_text()
    text = text.replace("name: baseline", f"name: {json.dumps(name)}" if name is not None else "")
    for old, new in replace.items():
        assert old in text
        text = text.replace(old, new)
    path = tmp_path / filename
    path.write_text(text)
    return path


# -- names ---------------------------------------------------------------------


@pytest.mark.parametrize("name", ["..", ".", "a/b", "../x", ".hidden", "-x", "x" * 101, "", "a\\b"])
def test_a_name_must_be_one_plain_folder_name(tmp_path, name, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "precious.txt").write_text("mine")
    cfg = config_named(tmp_path, name)
    assert main(["run", str(cfg), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "name:" in err and "plain folder name" in err and "Traceback" not in err
    assert (tmp_path / "precious.txt").read_text() == "mine" and (tmp_path / "c.yaml").exists()


def test_a_study_name_must_be_one_plain_folder_name(tmp_path):
    from vsopt.errors import ConfigError
    from vsopt.study.cases import load_study

    path = tmp_path / "s.yaml"
    path.write_text(f"name: '..'\nbase: {BASELINE}\ngrid: {{parameters.beta: [0, 0.1]}}\n")
    with pytest.raises(ConfigError, match="name: not a plain folder name"):
        load_study(path)


def test_sensible_names_are_accepted(tmp_path):
    from vsopt.config import load_config

    for name in ("baseline", "beta_sweep", "run-2.v3", "A1"):
        assert load_config(config_named(tmp_path, name)).name == name


def test_a_file_stem_that_is_not_a_plain_name_is_refused_by_the_writer(tmp_path, monkeypatch, capsys):
    """Without name:, ``..yaml`` has the stem '.': results/. would be results/ itself."""
    from vsopt.report.output import OutputRefused, results_folder

    monkeypatch.chdir(tmp_path)
    (tmp_path / "results").mkdir()
    (tmp_path / "results" / "other").mkdir()
    cfg = config_named(tmp_path, None, filename="..yaml")
    assert main(["run", str(cfg), "--quiet"]) == 2
    assert "cannot name a results folder '.'" in capsys.readouterr().err
    assert (tmp_path / "results" / "other").is_dir()
    for bad in (".", "..", "a/b", ""):
        with pytest.raises(OutputRefused):
            results_folder(tmp_path / "results", bad)
    assert results_folder(tmp_path / "results", "my run") == tmp_path / "results" / "my run"


# -- folders vsopt did not write ---------------------------------------------


def test_an_existing_folder_vsopt_did_not_write_is_refused(tmp_path, capsys, monkeypatch):
    import vsopt.analysis.pipeline

    # the modules the commands import bind run_analysis when first loaded: load them before the patch, so
    # that they keep the real function after this test (else a later test's optimizer meets not_now)
    import vsopt.optimize.run
    import vsopt.sensitivity.run  # noqa: F401

    def not_now(*args, **kwargs):
        raise AssertionError("the output should be refused before the analysis runs")

    monkeypatch.setattr(vsopt.analysis.pipeline, "run_analysis", not_now)
    p = tmp_path / "p"
    p.mkdir()
    (p / "notes.txt").write_text("notes")
    assert main(["run", str(BASELINE), "--out", str(p), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "was not written by vsopt" in err and "notes.txt" in err and "--force" in err and "Traceback" not in err
    assert (p / "notes.txt").read_text() == "notes" and sorted(os.listdir(p)) == ["notes.txt"]
    f = tmp_path / "file"
    f.write_text("data")
    assert main(["sensitivity", str(BASELINE), "--out", str(f), "--quiet"]) == 2
    assert "is not a folder" in capsys.readouterr().err and f.read_text() == "data"


def test_the_writer_itself_refuses_a_foreign_folder(tmp_path):
    from vsopt.report.output import OutputRefused

    p = tmp_path / "p"
    p.mkdir()
    (p / "notes.txt").write_text("notes")
    with pytest.raises(OutputRefused, match="not written by vsopt"):
        write(p, "new")
    assert sorted(os.listdir(p)) == ["notes.txt"] and debris(tmp_path) == []
    empty = tmp_path / "empty"
    empty.mkdir()
    write(empty, "new")  # an empty folder holds nothing to lose
    assert (empty / "a.txt").read_text() == "new"


def test_force_replaces_that_one_folder_and_nothing_else(tmp_path, monkeypatch, capsys):
    p = tmp_path / "p"
    (p / "sub").mkdir(parents=True)
    (p / "sub" / "notes.txt").write_text("notes")
    (tmp_path / "sibling.txt").write_text("sibling")
    write(p, "new", force=True)
    assert sorted(os.listdir(p)) == [".vsopt-output", "a.txt", "b.txt"]
    assert sorted(os.listdir(tmp_path)) == [".p.vsopt-lock", "p", "sibling.txt"]
    # never the working directory, a folder above it, or the file being run, --force or not
    work = tmp_path / "work"
    work.mkdir()
    cfg = work / "c.yaml"
    shutil.copy(BASELINE, cfg)
    monkeypatch.chdir(work)
    for out in (".", "..", str(tmp_path), "c.yaml"):
        assert main(["run", "c.yaml", "--out", out, "--force", "--quiet"]) == 2
        assert "cannot be the output folder" in capsys.readouterr().err
    assert cfg.read_text() == BASELINE.read_text() and (tmp_path / "sibling.txt").exists()


def test_a_folder_of_another_config_is_refused(tmp_path, monkeypatch, capsys):
    """A copy of baseline.yaml that keeps the name would overwrite the paper's results."""
    from vsopt.config import load_config
    from vsopt.report.output import OutputRefused, Owner

    monkeypatch.chdir(tmp_path)
    paper = Owner.of_config("run", load_config(BASELINE))
    write(tmp_path / "results" / "baseline", "paper", paper)
    copy = config_named(tmp_path, "baseline", filename="mine.yaml", **{"M: 67.1 kg": "M: 80 kg"})
    assert main(["run", str(copy), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "holds the results of another config" in err and str(BASELINE) in err and "--force" in err
    assert (tmp_path / "results" / "baseline" / "a.txt").read_text() == "paper"
    mine = Owner.of_config("run", load_config(copy))
    with pytest.raises(OutputRefused, match="another config"):
        write(tmp_path / "results" / "baseline", "mine", mine)
    # the same file edited, or another file with the same content, is the same config's folder
    write(tmp_path / "results" / "baseline", "edited", owner(source=paper.source, digest="changed"))
    write(tmp_path / "results" / "baseline", "same", owner(source="/elsewhere.yaml", digest="changed"))
    write(tmp_path / "results" / "baseline", "forced", mine, force=True)
    assert (tmp_path / "results" / "baseline" / "a.txt").read_text() == "forced"
    with pytest.raises(OutputRefused, match="vsopt study"):
        write(tmp_path / "results" / "baseline", "x", owner(kind="study", source=mine.source, digest=mine.digest))


def test_a_file_the_user_put_into_a_vsopt_folder_is_not_deleted(tmp_path, capsys):
    from vsopt.report.output import OutputRefused

    out = tmp_path / "res"
    write(out, "old")
    (out / "my_notes.txt").write_text("mine")
    with pytest.raises(OutputRefused, match=r"1 entry that vsopt did not write \(my_notes.txt\)"):
        write(out, "new")
    assert (out / "my_notes.txt").read_text() == "mine" and whole(out) == "old"
    write(out, "new", force=True)
    assert whole(out) == "new" and not (out / "my_notes.txt").exists()


def test_a_run_keeps_the_vsopt_sensitivity_subfolder_and_refuses_a_foreign_one(tmp_path):
    out = tmp_path / "r"
    write(out / "sensitivity", "sens", owner(kind="sensitivity"), keep=())
    write(out, "run1")  # the folder holds only another command's output: allowed
    write(out, "run2")
    assert (out / "sensitivity" / "a.txt").read_text() == "sens" and (out / "a.txt").read_text() == "run2"
    assert debris(tmp_path) == []


# -- the swap under SIGKILL -----------------------------------------------------

KILLER = textwrap.dedent("""
    import os, signal, sys, time
    from vsopt.report.output import Owner, atomic_directory
    target, text, kill_after = sys.argv[1], sys.argv[2], int(sys.argv[3])
    real, count = os.rename, [0]
    def rename(src, dst, *a, **k):
        real(src, dst, *a, **k)
        count[0] += 1
        if count[0] == kill_after:
            os.kill(os.getpid(), signal.SIGKILL)
    os.rename = rename
    with atomic_directory(target, Owner("run", "/nowhere/a.yaml", "aaaa", "res")) as tmp:
        for f in ("a.txt", "b.txt"):
            (tmp / f).write_text(text)
        if kill_after == 0:  # killed while writing
            os.kill(os.getpid(), signal.SIGKILL)
""")


def killed_write(target: Path, text: str, kill_after: int) -> int:
    proc = subprocess.run([sys.executable, "-c", KILLER, str(target), text, str(kill_after)], timeout=120)
    return proc.returncode


def whole(folder: Path) -> str | None:
    """The text of a whole results folder (every file the same, marker present), else None."""
    if not (folder / ".vsopt-output").is_file():
        return None
    texts = {(folder / f).read_text() for f in ("a.txt", "b.txt") if (folder / f).is_file()}
    return texts.pop() if len(texts) == 1 and (folder / "a.txt").is_file() and (folder / "b.txt").is_file() else None


@pytest.mark.parametrize("kill_after", [0, 1, 2, 3])
def test_a_kill_at_any_step_of_the_swap_loses_nothing(tmp_path, kill_after):
    """Renames: 1 old aside, 2 the kept sensitivity/ into the new, 3 new in. 0: killed while writing."""
    out = tmp_path / "res"
    write(out / "sensitivity", "sens", owner(kind="sensitivity"), keep=())
    write(out, "old")
    assert killed_write(out, "new", kill_after) == -signal.SIGKILL
    # at this instant the old or the new folder exists whole: at its place or aside
    candidates = [out, *tmp_path.glob(".res.vsopt-*")]
    assert any(whole(c) in ("old", "new") for c in candidates if c.is_dir())
    # the next writer repairs first: the folder is whole, sensitivity/ kept, no temporaries left
    from vsopt.report.output import folder_lock, recover

    with folder_lock(out):
        recover(out.resolve())
    expected = {0: "old", 1: "new", 2: "new", 3: "new"}[kill_after]  # a complete new folder is finished
    assert whole(out) == expected
    assert (out / "sensitivity" / "a.txt").read_text() == "sens"
    assert debris(tmp_path) == []
    write(out, "next")
    assert whole(out) == "next" and (out / "sensitivity" / "a.txt").read_text() == "sens"


def test_an_old_folder_comes_back_when_the_new_one_is_incomplete(tmp_path):
    """Killed between the renames with the new folder gone (say, removed by hand): the old one returns."""
    out = tmp_path / "res"
    write(out, "old")
    assert killed_write(out, "new", 1) == -signal.SIGKILL
    for p in tmp_path.glob(".res.vsopt-tmp-*"):
        shutil.rmtree(p)
    write(out, "next")  # the writer recovers, then writes over the restored folder (its marker matches)
    assert whole(out) == "next" and debris(tmp_path) == []
    assert killed_write(out, "new", 1) == -signal.SIGKILL
    for p in tmp_path.glob(".res.vsopt-tmp-*"):
        (p / ".vsopt-output").unlink()  # killed before the marker: incomplete
    from vsopt.report.output import prepare_output

    prepare_output(out, owner())
    assert whole(out) == "next" and debris(tmp_path) == []


# -- concurrent writers ----------------------------------------------------------

WRITER = textwrap.dedent("""
    import pathlib, sys, time
    from vsopt.report.output import Owner, atomic_directory
    target, text, rounds = sys.argv[1], sys.argv[2], int(sys.argv[3])
    ready = pathlib.Path(target).parent
    (ready / f"ready-{text}").touch()
    deadline = time.time() + 60
    while len(list(ready.glob("ready-*"))) < 2 and time.time() < deadline:  # start together
        time.sleep(0.01)
    for i in range(rounds):
        with atomic_directory(target, Owner("run", "/nowhere/a.yaml", "aaaa", "res")) as tmp:
            (tmp / "a.txt").write_text(f"{text}")
            time.sleep(0.02)  # widen the window in which the other writer acts
            (tmp / "b.txt").write_text(f"{text}")
""")


def test_two_concurrent_writers_take_turns(tmp_path):
    out = tmp_path / "res"
    procs = [
        subprocess.Popen([sys.executable, "-c", WRITER, str(out), who, "15"], stderr=subprocess.PIPE, text=True)
        for who in ("A", "B")
    ]
    errs = [p.communicate(timeout=180)[1] for p in procs]
    assert [p.returncode for p in procs] == [0, 0], errs
    assert whole(out) in ("A", "B") and debris(tmp_path) == []
    assert sorted(os.listdir(tmp_path)) == [".res.vsopt-lock", "ready-A", "ready-B", "res"]


def test_a_second_writer_waits_for_the_first(tmp_path):
    from vsopt.report.output import folder_lock

    out = tmp_path / "res"
    write(out, "first")
    order = []
    with folder_lock(out):
        t = threading.Thread(target=lambda: (write(out, "second"), order.append("second")))
        t.start()
        time.sleep(0.5)
        order.append("released")
    t.join(30)
    assert order == ["released", "second"] and whole(out) == "second"


def test_a_study_on_a_busy_folder_is_refused_and_runs_nothing(tmp_path, capsys):
    from vsopt.report.output import Owner, study_folder
    from vsopt.study.cases import load_study

    path = tmp_path / "s.yaml"
    path.write_text(f"name: s\nbase: {BASELINE}\ngrid: {{parameters.beta: [0, 0.1]}}\n")
    out = tmp_path / "out"
    with study_folder(out, Owner.of_study(load_study(path))):
        assert main(["study", str(path), "--out", str(out), "--workers", "1", "--quiet"]) == 1
    err = capsys.readouterr().err
    assert "another vsopt process" in err and f"pid {os.getpid()}" in err and "Traceback" not in err
    assert not (out / "study.sqlite").exists()


def test_a_study_refuses_a_folder_it_did_not_write(tmp_path, capsys):
    path = tmp_path / "s.yaml"
    path.write_text(f"name: s\nbase: {BASELINE}\ngrid: {{parameters.beta: [0, 0.1]}}\n")
    out = tmp_path / "out"
    out.mkdir()
    (out / "summary.json").write_text("{}")
    assert main(["study", str(path), "--out", str(out), "--workers", "1", "--quiet"]) == 2
    assert "was not written by vsopt" in capsys.readouterr().err
    assert sorted(os.listdir(out)) == ["summary.json"] and (out / "summary.json").read_text() == "{}"
    write(tmp_path / "run", "r")
    assert main(["study", str(path), "--out", str(tmp_path / "run"), "--quiet"]) == 2
    assert "holds the output of `vsopt run`" in capsys.readouterr().err


def test_a_study_removes_partial_files_of_a_killed_report(tmp_path):
    from vsopt.report.output import Owner, study_folder
    from vsopt.study.cases import load_study

    path = tmp_path / "s.yaml"
    path.write_text(f"name: s\nbase: {BASELINE}\ngrid: {{parameters.beta: [0, 0.1]}}\n")
    out = tmp_path / "out"
    who = Owner.of_study(load_study(path))
    with study_folder(out, who):
        pass
    (out / ".histograms.png.vsopt-part-0123abcd").write_bytes(b"partial")
    (out / "notes.vsopt-part-0123abcd").write_text("not a partial file's name")
    with study_folder(out, who):
        assert sorted(os.listdir(out)) == [".vsopt-output", "notes.vsopt-part-0123abcd"]


# -- full disks and OS errors -----------------------------------------------------


@pytest.fixture
def tiny_disk(tmp_path):
    """A 200 kB tmpfs (root only; skipped elsewhere)."""
    mnt = tmp_path / "disk"
    mnt.mkdir()
    if subprocess.run(["mount", "-t", "tmpfs", "-o", "size=200k", "tmpfs", str(mnt)], capture_output=True).returncode:
        pytest.skip("cannot mount a tmpfs here")
    try:
        yield mnt
    finally:
        subprocess.run(["umount", "-l", str(mnt)], capture_output=True)


def test_a_full_disk_keeps_the_previous_results_and_leaves_nothing(tiny_disk):
    from vsopt.report.output import OutputError, atomic_directory, write_atomic

    out = tiny_disk / "res"
    write(out, "old")
    with pytest.raises(OutputError, match="No space left on device.*previous results are unchanged"):
        with atomic_directory(out, owner()) as tmp:
            (tmp / "a.txt").write_text("new")
            (tmp / "big.bin").write_bytes(os.urandom(300_000))
    assert whole(out) == "old" and debris(tiny_disk) == []
    with pytest.raises(OSError) as info:  # the study's report files and figures
        write_atomic(tiny_disk / "fig.png", os.urandom(300_000))
    assert info.value.errno == errno.ENOSPC and info.value.filename == str(tiny_disk / "fig.png")
    assert sorted(os.listdir(tiny_disk)) == [".res.vsopt-lock", "res"]


def test_a_full_disk_during_a_real_run_leaves_nothing(tiny_disk, baseline_result):
    """The analysis' own writer (figures, npz) on a full disk: the error, not a traceback; nothing left."""
    from vsopt.report import write_analysis
    from vsopt.report.output import OutputError

    with pytest.raises(OutputError, match="No space left on device"):
        write_analysis(baseline_result, tiny_disk / "res")
    assert os.listdir(tiny_disk) == [".res.vsopt-lock"]


def test_an_os_error_is_one_line(tmp_path, capsys, monkeypatch):
    """Without a tmpfs: the figure writer's rename fails with ENOSPC, then the CLI reports it."""

    def no_space(src, dst):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(dst))

    from vsopt.report import output

    monkeypatch.setattr(output.os, "replace", no_space)
    with pytest.raises(OSError) as info:
        output.write_atomic(tmp_path / "f.png", b"png")
    assert info.value.errno == errno.ENOSPC and os.listdir(tmp_path) == []
    monkeypatch.undo()
    assert main(["run", str(BASELINE), "--out", "/dev/null/out", "--quiet"]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert "cannot write /dev/null/out: /dev/null is not a folder" in err


def test_the_cli_turns_any_os_error_into_one_line(tmp_path, capsys, monkeypatch):
    from vsopt import cli

    def broken(args):
        raise PermissionError(errno.EACCES, os.strerror(errno.EACCES), "/some/file")

    monkeypatch.setattr(cli, "_run", broken)
    assert cli.main(["run", str(BASELINE)]) == 1
    assert capsys.readouterr().err == "vsopt: error: Permission denied: /some/file\n"


# -- the umask (issue 9) -------------------------------------------------------------


@pytest.mark.parametrize("umask", [0o022, 0o002, 0o077])
def test_files_and_folders_follow_the_umask(tmp_path, umask):
    import matplotlib.pyplot as plt

    from vsopt.report.figures import save_figure
    from vsopt.report.output import atomic_directory

    old = os.umask(umask)
    try:
        out = tmp_path / "res"
        with atomic_directory(out, owner()) as tmp:
            (tmp / "plain.txt").write_text("x")
            save_figure(plt.figure(), tmp / "fig.png")
    finally:
        os.umask(old)
    mode = lambda p: p.stat().st_mode & 0o777
    assert mode(out) == 0o777 & ~umask
    files = (".vsopt-output", "plain.txt", "fig.png")
    assert {f.name: mode(f) for f in out.iterdir()} == {n: 0o666 & ~umask for n in files}
