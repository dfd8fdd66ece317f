"""The one atomic writer: whole files or nothing, with the mode a user's new file gets."""

import os
import stat

import pandas as pd
import pytest

from omni_analysis._files import write_atomic
from omni_analysis.reporting import write_text_atomic
from omni_analysis.sweep import write_results


@pytest.fixture
def umask_022():
    old = os.umask(0o022)
    yield
    os.umask(old)


def _mode(path):
    return stat.S_IMODE(path.stat().st_mode)


def test_new_files_get_the_umask_mode_not_0600(tmp_path, umask_022):
    rows = pd.DataFrame({"task_id": ["a"], "task_hash": ["h"], "status": ["ok"], "error": [""]})
    write_results(tmp_path / "results.csv", rows)
    write_text_atomic(tmp_path / "stability.json", "{}\n")
    write_atomic(tmp_path / "x.bin", lambda p: p.write_bytes(b"1"))
    for name in ("results.csv", "stability.json", "x.bin"):
        assert _mode(tmp_path / name) == 0o644, name


def test_a_replaced_file_keeps_its_mode(tmp_path, umask_022):
    target = tmp_path / "out.txt"
    target.write_text("old")
    target.chmod(0o600)
    write_atomic(target, lambda p: p.write_text("new"))
    assert target.read_text() == "new" and _mode(target) == 0o600


def test_a_failed_write_leaves_the_old_file_and_no_temporary(tmp_path):
    target = tmp_path / "out.txt"
    target.write_text("old")

    def half(p):
        p.write_text("ne")
        raise OSError("disk full")

    with pytest.raises(OSError, match="disk full"):
        write_atomic(target, half)
    assert target.read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.txt"]
