"""Safe output writing: checked first, atomic for files, in place for devices and pipes."""

from __future__ import annotations

import errno
import os
import stat
import threading

import pytest

from wba_rules import files
from wba_rules.errors import OutputError, WbaError
from wba_rules.files import check_writable, write_text_safely


def _layout(tmp_path):
    (tmp_path / "a_file").write_text("x")
    (tmp_path / "a_dir").mkdir()
    return tmp_path


@pytest.mark.parametrize("relative, message", [
    ("missing/out.json", "no such folder"),
    ("a_dir", "is a directory"),
    ("a_file/out.json", "is a file, not a folder"),
    ("a_file/deeper/out.json", "is under a file, not a folder"),
])
def test_unwritable_paths_are_named_with_the_problem(tmp_path, relative, message):
    root = _layout(tmp_path)
    before = sorted(p.name for p in root.rglob("*"))
    target = root / relative
    for attempt in (check_writable, lambda p: write_text_safely(p, "data")):
        with pytest.raises(OutputError) as caught:
            attempt(target)
        assert str(caught.value).startswith(f"{target}: ") and message in str(caught.value)
        assert isinstance(caught.value, WbaError) and isinstance(caught.value, OSError)
    assert sorted(p.name for p in root.rglob("*")) == before  # no stray .tmp beside it, nothing created


def test_a_path_in_proc_cannot_be_created():
    with pytest.raises(OutputError, match=r"^/proc/x: not writable: "):
        check_writable("/proc/x")


def test_a_folder_without_write_permission_is_reported(tmp_path, monkeypatch):
    def refuse(path, flags, mode=0o777):
        raise PermissionError(errno.EACCES, "Permission denied")

    monkeypatch.setattr(files.os, "open", refuse)  # root ignores mode bits, so the refusal is simulated
    with pytest.raises(OutputError, match=r"out\.json: not writable: Permission denied$"):
        check_writable(tmp_path / "out.json")


def test_a_regular_file_is_replaced_atomically_keeping_its_mode(tmp_path):
    target = tmp_path / "out.json"
    target.write_text("old")
    target.chmod(0o640)
    write_text_safely(target, "new")
    assert target.read_text() == "new" and stat.S_IMODE(target.stat().st_mode) == 0o640
    assert [p.name for p in tmp_path.iterdir()] == ["out.json"]


def test_a_failed_write_keeps_the_old_file_and_leaves_no_temporary(tmp_path, monkeypatch):
    target = tmp_path / "out.json"
    target.write_text("old")

    def full(descriptor):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(files.os, "fsync", full)
    with pytest.raises(OutputError, match=r"out\.json: No space left on device$"):
        write_text_safely(target, "new")
    assert target.read_text() == "old" and [p.name for p in tmp_path.iterdir()] == ["out.json"]


def test_a_symlink_is_written_through_and_stays_a_link(tmp_path):
    real = tmp_path / "real.json"
    real.write_text("old")
    link = tmp_path / "link.json"
    link.symlink_to(real)
    write_text_safely(link, "new")
    assert link.is_symlink() and real.read_text() == "new"


def test_a_named_pipe_is_written_in_place_not_replaced(tmp_path):
    pipe = tmp_path / "pipe"
    os.mkfifo(pipe)
    received = []
    reader = threading.Thread(target=lambda: received.append(pipe.read_text()), daemon=True)
    reader.start()
    write_text_safely(pipe, "through the pipe")
    reader.join(timeout=10)
    assert received == ["through the pipe"]
    assert stat.S_ISFIFO(os.lstat(pipe).st_mode)  # a rename would have put a regular file here


def test_a_device_that_fails_the_write_is_one_line(tmp_path, monkeypatch):
    pipe = tmp_path / "device"
    os.mkfifo(pipe)  # stands for a device: not a regular file, so written in place

    class Full:
        def __enter__(self):
            return self

        def __exit__(self, *exc):
            raise OSError(errno.ENOSPC, "No space left on device")  # /dev/full fails when the buffer is flushed

        def write(self, text):
            return len(text)

    monkeypatch.setattr(files, "open", lambda *a, **k: Full(), raising=False)
    with pytest.raises(OutputError, match=r"device: No space left on device$"):
        write_text_safely(pipe, "data")
    assert stat.S_ISFIFO(os.lstat(pipe).st_mode)


def test_dash_is_stdout(capsys):
    check_writable("-")
    write_text_safely("-", "to stdout\n")
    assert capsys.readouterr().out == "to stdout\n"
