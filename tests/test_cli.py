"""The ``snmode`` command line: help, version, and the module entry point."""

import argparse
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import snmode_drake
from snmode_drake.cli import main

ROOT = Path(__file__).resolve().parents[1]


def test_help_exits_zero_and_lists_demo(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["--help"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    assert out.startswith("usage: snmode")
    assert "demo" in out


def test_no_command_prints_help_and_returns_zero(capsys):
    assert main([]) == 0
    out = capsys.readouterr().out
    assert "usage: snmode" in out
    assert "demo" in out


def test_version_prints_version(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0
    assert capsys.readouterr().out.strip() == f"snmode {snmode_drake.__version__}"


def test_demo_options_parse():
    from snmode_drake.cli import build_parser

    args = build_parser().parse_args(["demo"])
    assert (args.manifold, args.steps, args.seed, args.points) == ("S3", 300, 0, 10000)
    args = build_parser().parse_args(["demo", "--steps", "5", "--points", "7", "--seed", "3"])
    assert (args.steps, args.points, args.seed) == (5, 7, 3)


def test_python_m_snmode_drake_help():
    proc = subprocess.run(
        [sys.executable, "-m", "snmode_drake", "--help"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert proc.returncode == 0, proc.stderr
    assert "demo" in proc.stdout


def test_installed_console_script_help():
    script = Path(sys.executable).with_name("snmode")
    exe = str(script) if script.exists() else shutil.which("snmode")
    if exe is None:
        pytest.skip("console script `snmode` not installed (run `make venv`)")
    proc = subprocess.run([exe, "--help"], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert "demo" in proc.stdout


def test_closed_stdout_ends_quietly_with_sigpipe_status():
    # `snmode data list | head -1`: the reader goes before the output is written. The command
    # stops with 141 (128 + SIGPIPE) and writes no traceback, like other command-line tools.
    proc = subprocess.Popen(
        [sys.executable, "-m", "snmode_drake", "data", "list"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    proc.stdout.close()
    stderr = proc.stderr.read()
    proc.stderr.close()
    assert proc.wait(timeout=60) == 141, stderr
    assert "Traceback" not in stderr and "BrokenPipeError" not in stderr, stderr


SCRIPTS = sorted(
    p.relative_to(ROOT).as_posix()
    for folder in ("experiments", "benchmarks")
    for p in (ROOT / folder).glob("*.py")
    if '__name__ == "__main__"' in p.read_text()
)


@pytest.mark.parametrize("wrapped", [False, True])
def test_run_main_ends_quietly_when_the_reader_has_gone(wrapped):
    # What `python experiments/report.py | head -0` does to a script that prints: without
    # run_main the interpreter's last flush fails and says so (BrokenPipeError, a failure status)
    code = "print('Met per family: ...')"
    if wrapped:
        code = f"from snmode_drake.cli import run_main\nraise SystemExit(run_main(lambda: {code}))"
    proc = subprocess.Popen(
        [sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    proc.stdout.close()
    stderr = proc.stderr.read()
    proc.stderr.close()
    if wrapped:
        assert proc.wait(timeout=60) == 141 and stderr == "", stderr
    else:
        assert proc.wait(timeout=60) != 0 and "BrokenPipeError" in stderr


@pytest.mark.parametrize("script", SCRIPTS)
def test_every_script_runs_its_main_through_run_main(script):
    text = (ROOT / script).read_text()
    main_block = text[text.index('if __name__ == "__main__":') :]
    assert "raise SystemExit(run_main(main))" in main_block


def test_broken_pipe_of_another_kind_is_not_swallowed(monkeypatch):
    # Only a closed stdout ends quietly; a BrokenPipeError from elsewhere still raises.
    from snmode_drake import cli

    def handler(args):
        raise BrokenPipeError("a subprocess went away")

    parser = argparse.ArgumentParser()
    parser.set_defaults(handler=handler)
    monkeypatch.setattr(cli, "build_parser", lambda: parser)
    with pytest.raises(BrokenPipeError, match="subprocess"):
        cli.main([])


MODEL = str(Path(snmode_drake.__file__).parent / "models" / "shelving.npz")


@pytest.mark.parametrize(
    ("argv", "name"),
    [
        (["data", "plot", "rlasa-s3:GShape", "--out", "OUT"], "out.png"),
        (["data", "generate", "shelving", "--out", "OUT"], "out.npz"),
        (["eval", MODEL, "--plot", "OUT"], "out.png"),
        (["eval", MODEL, "--curve", "OUT"], "out.png"),
        (["sweep", MODEL, "--starts", "2", "--plot", "OUT"], "out.png"),
        (["simulate", MODEL, "--plot", "OUT"], "out.png"),
        (["record", MODEL, "--out", "OUT"], "out.html"),
        (["record", MODEL, "--out", "NEW", "--screenshot", "OUT"], "out.png"),
    ],
)
def test_an_existing_output_is_refused_before_any_work_and_kept(argv, name, tmp_path, capsys):
    """No command replaces a file that exists unless --force (issue 29); it says so, exit 2."""
    out = tmp_path / name
    out.write_bytes(b"keep me")
    argv = [
        str(out) if a == "OUT" else str(tmp_path / "new.html") if a == "NEW" else a for a in argv
    ]
    if argv[0] in ("simulate", "record"):
        pytest.importorskip("pydrake")
    assert main(argv) == 2
    assert "exists; --force to replace it" in capsys.readouterr().err
    assert out.read_bytes() == b"keep me"
    assert not (tmp_path / "new.html").exists()


def test_a_robot_sweep_folder_of_an_earlier_sweep_is_refused(tmp_path, capsys):
    pytest.importorskip("pydrake")
    (tmp_path / "sweep_robot.csv").write_text("keep me")
    argv = ["sweep", MODEL, "--level", "robot", "--joint-starts", "1", "--pose-starts", "0"]
    assert main([*argv, "--out-dir", str(tmp_path)]) == 2
    assert "holds an earlier sweep's sweep_robot.csv; --force" in capsys.readouterr().err
    assert (tmp_path / "sweep_robot.csv").read_text() == "keep me"


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["verify", MODEL, "--points", "100000000"], "--points must be in 1..5,000,000"),
        (["sweep", MODEL, "--starts", "10000000"], "--starts must be at most 1,000,000"),
        (["demo", "--perturbed", "5000", "--out", "OUT"], "--perturbed must be at most 1,000"),
        (
            ["sweep", MODEL, "--level", "robot", "--joint-starts", "1000000", "--out-dir", "OUT"],
            "n_joint must be at most 100,000",
        ),
    ],
)
def test_sizes_that_would_exhaust_memory_or_time_are_refused_at_once(
    argv, message, tmp_path, capsys
):
    """Upper bounds with a message instead of a MemoryError traceback or a day's run (issue 29)."""
    if argv[0] == "demo" or "robot" in argv:
        pytest.importorskip("pydrake")
    argv = [str(tmp_path / "out") if a == "OUT" else a for a in argv]
    assert main(argv) == 2
    assert message in capsys.readouterr().err


def test_ctrl_c_ends_with_130_and_one_line_not_a_traceback(capsys):
    from snmode_drake.cli import run_main

    def interrupted():
        raise KeyboardInterrupt

    assert run_main(interrupted) == 130
    err = capsys.readouterr().err
    assert err.endswith(": interrupted\n") and "Traceback" not in err


def test_simulate_and_record_default_to_the_demos_durations():
    """Long enough for the embedded model to converge (it needs about 7.6 s), as the demo's."""
    pytest.importorskip("pydrake")
    from diagrams import shelving_demo as demo
    from snmode_drake import cli

    assert (cli.SIMULATE_DURATION, cli.RECORD_DURATION) == (demo.DURATION, demo.RECORD_DURATION)
    args = cli.build_parser().parse_args(["record", MODEL, "--out", "r.html"])
    assert args.duration == demo.RECORD_DURATION
    assert cli.build_parser().parse_args(["simulate", MODEL]).duration == demo.DURATION
