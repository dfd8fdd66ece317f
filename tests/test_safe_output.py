"""The report writer never loses or leaves anything."""

import errno
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from omni_analysis.cli import EXIT_FAILED, EXIT_IO, EXIT_USAGE, main
from omni_analysis.reporting import (
    MANIFEST,
    OutputWriteError,
    ReportFolder,
    UnsafeOutputError,
    write_text_atomic,
)


def _write_run(out, files, **kwargs):
    folder = ReportFolder(out, **kwargs)
    folder.check(files)
    with folder:
        for rel, text in files.items():
            folder.write_text(rel, text)
        return folder.commit()


def _no_debris(folder: Path):
    assert not list(folder.rglob(".omni-report-*")), "staging folder left behind"
    assert not list(folder.rglob("*.tmp")), "temporary file left behind"


# ------------------------------------------------------------------ the folder itself


def test_refuses_root_and_home(tmp_path, monkeypatch, capsys):
    with pytest.raises(UnsafeOutputError, match="root folder"):
        ReportFolder("/")
    home = tmp_path / "home"
    home.mkdir()
    monkeypatch.setenv("HOME", str(home))
    with pytest.raises(UnsafeOutputError, match="home folder"):
        ReportFolder(home)
    assert main(["report", "--out", "/", "--quiet"]) == EXIT_USAGE
    assert "root folder" in capsys.readouterr().err
    assert list(home.iterdir()) == []


def test_refuses_a_file_as_folder(tmp_path):
    f = tmp_path / "x"
    f.write_text("user")
    with pytest.raises(UnsafeOutputError, match="exists and is not a folder"):
        ReportFolder(f)


def test_never_overwrites_a_users_file(tmp_path):
    out = tmp_path / "rep"
    out.mkdir()
    (out / "README.md").write_text("my own readme")
    with pytest.raises(UnsafeOutputError, match=r"did not write.*README\.md.*--force"):
        _write_run(out, {"README.md": "report", "model.md": "m"})
    assert (out / "README.md").read_text() == "my own readme"
    assert sorted(p.name for p in out.iterdir()) == ["README.md"]
    _write_run(out, {"README.md": "report"}, force=True)  # only when asked
    assert (out / "README.md").read_text() == "report\n"


def test_replaces_its_own_files_but_not_after_the_user_changed_them(tmp_path):
    out = tmp_path / "rep"
    _write_run(out, {"a.md": "one", "figures/f.png": "png"})
    _write_run(out, {"a.md": "two", "figures/f.png": "png2"})  # its own, unchanged: fine
    assert (out / "a.md").read_text() == "two\n"
    (out / "a.md").write_text("edited by the user")
    with pytest.raises(UnsafeOutputError, match="changed"):
        _write_run(out, {"a.md": "three"})
    assert (out / "a.md").read_text() == "edited by the user"


def test_removes_stale_files_of_an_earlier_run_only(tmp_path):
    out = tmp_path / "rep"
    _write_run(out, {"a.md": "a", "b.md": "b", "figures/old.png": "x", "c.md": "c"})
    (out / "mine.txt").write_text("user")
    (out / "c.md").write_text("the user edited this one")
    _write_run(out, {"a.md": "a2"})
    assert not (out / "b.md").exists() and not (out / "figures").exists()
    assert (out / "mine.txt").read_text() == "user"
    assert (out / "c.md").read_text() == "the user edited this one"  # changed: kept
    manifest = json.loads((out / MANIFEST).read_text())
    assert manifest["files"].keys() == {"a.md"}
    _no_debris(out)


def test_stages_inside_the_output_folder(tmp_path):
    """Renames never cross file systems: the staging folder is inside ``out`` itself."""
    out = tmp_path / "rep"
    folder = ReportFolder(out)
    with folder:
        assert folder.staging is not None and folder.staging.parent == out.resolve()
        folder.write_text("a.md", "a")
        folder.commit()
    _no_debris(out)


def test_a_mount_point_as_output(tmp_path):
    """A tmpfs mounted at ``--out`` (a docker volume is the same): EXDEV before the fix."""
    mnt = tmp_path / "mnt"
    mnt.mkdir()
    done = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", "size=8m", "tmpfs", str(mnt)], capture_output=True
    )
    if done.returncode != 0:
        pytest.skip("cannot mount a tmpfs here (needs root)")
    try:
        _write_run(mnt, {"a.md": "a", "figures/b.png": "b"})
        assert (mnt / "a.md").read_text() == "a\n" and (mnt / "figures" / "b.png").exists()
        _no_debris(mnt)
    finally:
        subprocess.run(["umount", str(mnt)], check=False)


def test_an_error_while_writing_leaves_the_folder_as_it_was(tmp_path, monkeypatch):
    out = tmp_path / "rep"
    _write_run(out, {"a.md": "a"})
    before = {p: p.read_bytes() for p in out.rglob("*") if p.is_file()}

    def disk_full(self, *args, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device")

    folder = ReportFolder(out)
    with pytest.raises(OutputWriteError, match="No space left on device"), folder:
        folder.write_text("a.md", "new")
        monkeypatch.setattr(Path, "write_text", disk_full)
        folder.write_text("b.md", "b")
    monkeypatch.undo()
    assert {p: p.read_bytes() for p in out.rglob("*") if p.is_file()} == before
    _no_debris(out)


def test_a_folder_it_created_is_removed_on_failure(tmp_path):
    out = tmp_path / "new" / "rep"
    with pytest.raises(RuntimeError), ReportFolder(out) as folder:
        folder.write_text("a.md", "a")
        raise RuntimeError("analysis failed")
    assert not (tmp_path / "new").exists()


def test_write_text_atomic(tmp_path):
    target = tmp_path / "r.json"
    write_text_atomic(target, "{}\n")
    assert target.read_text() == "{}\n"
    with pytest.raises(UnsafeOutputError, match="is a folder"):
        write_text_atomic(tmp_path, "{}")
    with pytest.raises(OutputWriteError, match="cannot write"):
        write_text_atomic(tmp_path / "missing" / "r.json", "{}")
    _no_debris(tmp_path)


# ------------------------------------------------------------------ the command line


def _never_compute(monkeypatch):
    import omni_analysis.reporting.analyses as analyses

    def fail(*args, **kwargs):
        raise AssertionError("the analysis must not start")

    monkeypatch.setattr(analyses, "analyse", fail)


def test_report_refuses_before_computing(tmp_path, monkeypatch, capsys):
    _never_compute(monkeypatch)
    out = tmp_path / "rep"
    out.mkdir()
    (out / "summary.json").write_text('{"mine": true}')
    assert main(["report", "--out", str(out)]) == EXIT_USAGE
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "summary.json" in err and "--force" in err
    assert (out / "summary.json").read_text() == '{"mine": true}'


def test_unwritable_output_fails_before_computing_with_exit_3(tmp_path, monkeypatch, capsys):
    """A read-only folder (or an unwritable parent): one line, exit 3, nothing computed."""
    import tempfile

    _never_compute(monkeypatch)

    def read_only(*args, **kwargs):
        raise OSError(errno.EROFS, "Read-only file system")

    monkeypatch.setattr(tempfile, "mkdtemp", read_only)
    import omni_analysis.cli.report as report_command

    def warm_up(*args):
        raise AssertionError("the simulator core must not be loaded (or compiled) first")

    monkeypatch.setattr(report_command, "warm_up", warm_up)
    assert main(["report", "--out", str(tmp_path / "rep")]) == EXIT_IO
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Read-only file system" in err
    assert "Traceback" not in err
    assert not (tmp_path / "rep").exists()


def test_internal_errors_are_not_bad_arguments(monkeypatch, capsys):
    import omni_analysis.certify.stability as stability

    def broken(*args, **kwargs):
        raise ValueError("an internal inconsistency")

    monkeypatch.setattr(stability, "certify", broken)
    assert main(["lmi"]) == EXIT_FAILED
    assert "the analysis could not finish: an internal inconsistency" in capsys.readouterr().err


def test_lmi_json_onto_a_folder_or_a_users_file(tmp_path, capsys, certify_once):
    assert main(["lmi", "--json", str(tmp_path)]) == EXIT_USAGE
    assert "is a folder" in capsys.readouterr().err
    mine = tmp_path / "mine.json"
    mine.write_text('{"mine": 1}')
    assert main(["lmi", "--json", str(mine)]) == EXIT_USAGE
    assert "not an omni-analysis lmi result" in capsys.readouterr().err
    assert mine.read_text() == '{"mine": 1}'
    assert not certify_once, "refused before computing"
    ours = tmp_path / "lmi.json"
    assert main(["lmi", "--json", str(ours), "--quiet"]) == 0
    assert main(["lmi", "--json", str(ours), "--quiet"]) == 0  # its own result: replaced
    assert capsys.readouterr().out == ""  # --quiet
    _no_debris(tmp_path)


def test_version_and_help_list_the_exit_codes(capsys):
    with pytest.raises(SystemExit) as info:
        main(["--version"])
    assert info.value.code == 0 and capsys.readouterr().out.startswith("omni-analysis ")
    with pytest.raises(SystemExit):
        main(["report", "--help"])
    text = capsys.readouterr().out
    for code in ("0 ", "1 ", "2 ", "3 ", "130", "143"):
        assert f"  {code}" in text


def test_a_typo_is_answered_without_importing_the_numerical_stack():
    code = (
        "import sys\n"
        "from omni_analysis.cli import main\n"
        "try:\n    main(['reprot'])\nexcept SystemExit as e:\n    print(e.code)\n"
        "print(sorted(m for m in ('cvxpy', 'control', 'scipy', 'matplotlib') if m in sys.modules))"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.stdout.split() == ["2", "[]"], done.stderr
    assert "invalid choice: 'reprot'" in done.stderr


def _cli(*args):
    exe = Path(sys.executable).with_name("omni-analysis")
    return subprocess.Popen(
        [str(exe), *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )


@pytest.mark.parametrize(("sig", "code"), [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
def test_a_signal_cleans_up_and_exits_with_one_line(tmp_path, sig, code):
    out = tmp_path / "rep"
    proc = _cli("report", "--out", str(out), "--cases", "1")
    deadline = time.monotonic() + 120
    while not list(out.glob(".omni-report-*")):  # wait until it is staging
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline, "the report never started staging"
        time.sleep(0.05)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == code, err
    lines = [line for line in err.splitlines() if not line.endswith(" ...")]
    assert len(lines) == 1 and "partial output removed" in lines[0], err
    assert "Traceback" not in err
    assert not out.exists(), "the folder it created is gone"
    assert list(tmp_path.iterdir()) == []
    os.sync()


def test_atomic_files_get_ordinary_permissions(tmp_path):
    target = tmp_path / "r.json"
    write_text_atomic(target, "{}\n")
    umask = os.umask(0)
    os.umask(umask)
    assert target.stat().st_mode & 0o777 == 0o666 & ~umask  # not mkstemp's 0600
    target.chmod(0o640)
    write_text_atomic(target, "{}\n")
    assert target.stat().st_mode & 0o777 == 0o640  # a replaced file keeps its mode


def test_a_swallowed_signal_takes_effect_at_the_next_progress_line():
    # a signal landing in a ctypes callback (numba loading its cache) raises there, and the
    # callback swallows it: the CLI remembers it and raises at the next progress point
    from omni_analysis.cli import _common

    say = _common.progress(quiet=True)
    say("nothing pending")
    _common.PENDING[:] = [signal.SIGINT]
    try:
        with pytest.raises(KeyboardInterrupt):
            say("after the callback")
        _common.PENDING[:] = [signal.SIGTERM]
        with pytest.raises(_common.Terminated):
            say("after the callback")
    finally:
        _common.PENDING.clear()


def test_a_signal_in_a_finalizer_is_delivered_again_not_raised_there():
    import sys

    from omni_analysis.cli._common import in_unraisable_context

    seen = []

    class Finalized:
        def __del__(self):
            seen.append(in_unraisable_context(sys._getframe()))

    Finalized()  # collected at once: its __del__ runs here
    assert seen == [True]
    assert in_unraisable_context(sys._getframe()) is False


def _forge_manifest(out, entries):
    import hashlib
    import json as _json

    files = {rel: hashlib.sha256(path.read_bytes()).hexdigest() for rel, path in entries.items()}
    (out / ".omni-analysis-manifest.json").write_text(_json.dumps({"files": files}))


def test_a_forged_manifest_never_deletes_files_outside_the_folder(tmp_path):
    from omni_analysis.reporting.safe_output import ManifestWarning

    out = tmp_path / "out"
    out.mkdir()
    outside = tmp_path / "v.txt"
    outside.write_text("the user's file")
    absolute = tmp_path / "abs.txt"
    absolute.write_text("another")
    (out / "elsewhere").symlink_to(tmp_path)
    _forge_manifest(
        out,
        {"../v.txt": outside, str(absolute): absolute, "elsewhere/v.txt": outside},
    )
    with pytest.warns(ManifestWarning) as seen:
        folder = ReportFolder(out, known=["model.md"])
    assert folder.previous == {}
    assert len(seen) == 3
    with folder:
        folder.write_text("model.md", "# model\n")
        folder.commit()
    assert outside.read_text() == "the user's file" and absolute.exists()


def test_a_manifest_entry_that_is_not_ours_is_not_deleted_as_stale(tmp_path):
    from omni_analysis.reporting.safe_output import ManifestWarning

    out = tmp_path / "out"
    out.mkdir()
    notes = out / "notes.txt"
    notes.write_text("mine")
    _forge_manifest(out, {"notes.txt": notes})
    with pytest.warns(ManifestWarning, match="not a file omni-analysis writes"):
        folder = ReportFolder(out, known=["model.md"])
    with folder:
        folder.write_text("model.md", "# model\n")
        folder.commit()
    assert notes.read_text() == "mine"


def test_a_linked_subfolder_is_refused_even_with_force(tmp_path):
    out, elsewhere = tmp_path / "out", tmp_path / "elsewhere"
    out.mkdir()
    elsewhere.mkdir()
    (out / "figures").symlink_to(elsewhere)
    for force in (False, True):
        with pytest.raises(UnsafeOutputError, match="is a link"):
            ReportFolder(out, force=force).check(["figures/case1_pose.png"])
    assert list(elsewhere.iterdir()) == []


def test_the_report_command_refuses_a_linked_figures_folder(tmp_path, capsys):
    from omni_analysis.cli import main

    out, elsewhere = tmp_path / "rep", tmp_path / "elsewhere"
    out.mkdir()
    elsewhere.mkdir()
    (out / "figures").symlink_to(elsewhere)
    assert main(["report", "--out", str(out), "--force"]) == 2
    assert "is a link" in capsys.readouterr().err
    assert list(elsewhere.iterdir()) == []


def test_a_killed_runs_staging_folder_is_removed_by_the_next_run(tmp_path):
    from omni_analysis.reporting.safe_output import _host, remove_abandoned_staging

    child = subprocess.run(
        [sys.executable, "-c", "import os; print(os.getpid())"],
        text=True,
        capture_output=True,
        check=True,
    )
    dead = int(child.stdout)  # a process that has ended
    host = _host()
    killed = tmp_path / f".omni-report-{dead}@{host}-abc123"
    (killed / "figures").mkdir(parents=True)
    (killed / "figures" / "a.png").write_bytes(b"png")
    alive = tmp_path / f".omni-report-{os.getpid()}@{host}-def456"  # a run still writing
    alive.mkdir()
    elsewhere = tmp_path / f".omni-report-{dead}@another.host-ghi789"  # a shared file system
    elsewhere.mkdir()
    target = tmp_path / "users_folder"
    target.mkdir()
    (target / "keep.txt").write_text("mine")
    link = tmp_path / f".omni-report-{dead}@{host}-jkl012"
    link.symlink_to(target, target_is_directory=True)
    other = tmp_path / ".omni-report-legacy"
    other.mkdir()
    assert remove_abandoned_staging(tmp_path) == [killed]
    assert not killed.exists()
    assert alive.is_dir() and elsewhere.is_dir() and other.is_dir() and link.is_symlink()
    assert (target / "keep.txt").read_text() == "mine"
    # and a report run does it on its own, before it stages
    stale = tmp_path / f".omni-report-{dead}@{host}-mno345"
    stale.mkdir()
    _write_run(tmp_path, {"a.md": "x"}, force=True)
    assert not stale.exists() and alive.is_dir()
