"""Atomic writes (snmode_drake.fileio): whole or untouched, umask permissions, CSV options."""

import os
import stat

import pytest

from snmode_drake.fileio import check_output_dir, umask, write_atomic, write_csv_atomic


def test_write_replaces_the_file_whole_with_umask_permissions(tmp_path):
    p = tmp_path / "a.txt"
    p.write_text("old")
    assert write_atomic(p, "new é") == p
    assert p.read_bytes() == "new é".encode()
    assert stat.S_IMODE(p.stat().st_mode) == 0o666 & ~umask()
    write_atomic(p, b"\x00\x01")
    assert p.read_bytes() == b"\x00\x01"
    assert os.listdir(tmp_path) == ["a.txt"]  # no temporary left


def test_a_failed_write_leaves_the_old_file_and_no_temporary(tmp_path):
    p = tmp_path / "a.txt"
    p.write_text("old")
    with pytest.raises(TypeError):
        write_atomic(p, 3.5)
    assert p.read_text() == "old" and os.listdir(tmp_path) == ["a.txt"]
    with pytest.raises(FileNotFoundError):
        write_atomic(tmp_path / "missing" / "b.txt", "x")


def test_csv_rows_with_writer_options(tmp_path):
    p = tmp_path / "rows.csv"
    rows = [{"a": 1, "b": 2, "extra": 9}, {"a": 3, "b": 4}]
    with pytest.raises(ValueError):
        write_csv_atomic(p, rows, ["a", "b"])
    assert not p.exists() and os.listdir(tmp_path) == []
    write_csv_atomic(p, rows, ["a", "b"], extrasaction="ignore", lineterminator="\n")
    assert p.read_text() == "a,b\n1,2\n3,4\n"


def test_check_output_dir_takes_a_folder_that_is_there_or_can_be_made(tmp_path):
    assert check_output_dir(tmp_path, names=("a.csv",)) == tmp_path
    new = tmp_path / "new" / "deeper"
    assert check_output_dir(new, "--out-dir", names=("a.csv",)) == new
    assert list(tmp_path.iterdir()) == []  # nothing made, no probe left
    (tmp_path / "a.csv").write_text("x")
    assert check_output_dir(tmp_path, names=("a.csv",), force=True) == tmp_path


def test_check_output_dir_names_the_flag_and_the_problem(tmp_path):
    a_file = tmp_path / "file"
    a_file.write_text("x")
    (tmp_path / "b.png").mkdir()
    cases = [
        (a_file, (), f"--out-dir {a_file}: is a file, not a folder"),
        (a_file / "sub", (), f"--out-dir {a_file / 'sub'}: {a_file} is a file, not a folder"),
        (tmp_path, ("a.csv", "b.png"), f"--out-dir {tmp_path / 'b.png'}: is a folder"),
        (tmp_path, ("file",), f"--out-dir {a_file}: exists; --force to replace it"),
    ]
    if os.path.isdir("/proc") and os.path.isdir("/sys"):
        cases += [
            ("/proc/x/y", (), "--out-dir /proc/x/y: cannot make it in /proc ("),
            ("/sys", ("a.csv",), "--out-dir /sys: cannot write in /sys ("),
        ]
    for path, names, message in cases:
        with pytest.raises(ValueError) as e:
            check_output_dir(path, "--out-dir", names=names)
        assert str(e.value).startswith(message)
