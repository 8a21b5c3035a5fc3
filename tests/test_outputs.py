"""Where commands write: output paths checked before any work, figure formats by extension, no leftovers.

- ``--out`` under an existing regular file (``README.md/x.png``) is bad input for every command that
  writes, found before anything is computed;
- a figure's format follows its extension (PNG, PDF, SVG; checked by the files' magic bytes); any other
  extension is bad input;
- a writer killed with SIGKILL leaves its temporary file, named after its host and pid; the next write
  into the folder removes it, and leaves the temporaries of live writers alone.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from cli_helpers import run_cli
from raildrive.io import _atomic
from raildrive.io._atomic import atomic_output, remove_stale_temporaries, temporary_prefix
from test_result_io import make_result

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
PDF_MAGIC = b"%PDF-"


def figure_kind(path: Path) -> str:
    """What a figure file is, by its first bytes."""
    head = path.read_bytes()[:400]
    if head.startswith(PNG_MAGIC):
        return "png"
    if head.startswith(PDF_MAGIC):
        return "pdf"
    if head.lstrip().startswith(b"<?xml") and b"<svg" in head:
        return "svg"
    return "unknown"


@pytest.fixture
def nc_file(tmp_path) -> Path:
    return make_result().save(tmp_path / "res.nc")


# -- output paths -----------------------------------------------------------------------------------

COMMANDS = {
    "campbell": ["campbell", "--out", "{out}/x.png"],
    "plot": ["plot", "{nc}", "v", "--out", "{out}/x.png"],
    "export-csv": ["export", "{nc}", "--csv", "--out", "{out}/x.csv"],
    "export-mat": ["export", "{nc}", "--mat", "--out", "{out}/x.mat"],
    "run": ["run", "acceleration", "--duration", "0.01", "--out", "{out}/d"],
    "sweep": ["sweep", "ktr-modal", "--workers", "0", "--out", "{out}/d"],
    "design": ["design", "stiffness", "--element", "k_R", "--out", "{out}/d"],
    "reproduce-resonance": ["reproduce", "resonance", "--quick", "--out", "{out}/d"],
    "reproduce-adhesion": ["reproduce", "adhesion", "--quick", "--out", "{out}/d"],
    "vehicle": ["vehicle", "--out", "{out}/x.png"],
    "fmu": ["fmu", "export", "{out}/x.fmu"],
}


@pytest.mark.parametrize("command", list(COMMANDS))
def test_out_under_a_regular_file_is_bad_input_before_any_work(tmp_path, nc_file, command):
    blocker = tmp_path / "README.md"
    blocker.write_text("a file, not a folder\n", encoding="utf-8")
    argv = [a.format(out=blocker, nc=nc_file) for a in COMMANDS[command]]
    start = time.perf_counter()
    code, out, err = run_cli(argv)
    elapsed = time.perf_counter() - start
    assert code == 2, err
    assert "Traceback" not in err and out == ""
    assert f"'{blocker}' is a file, not a folder" in err
    assert blocker.read_text(encoding="utf-8") == "a file, not a folder\n"
    # checked first: no simulation, no analysis ran (each of these takes seconds to minutes otherwise)
    assert elapsed < 5.0, elapsed


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["campbell", "--out", "{tmp}"], "is a folder, not a file"),
        (["run", "acceleration", "--out", "{tmp}/f.txt"], "the output folder is a file"),
        (["sweep", "ktr-modal", "--out", "{tmp}/f.txt"], "the output folder is a file"),
    ],
)
def test_out_of_the_wrong_kind_is_bad_input(tmp_path, argv, needle):
    (tmp_path / "f.txt").write_text("x", encoding="utf-8")
    code, _out, err = run_cli([a.format(tmp=tmp_path) for a in argv])
    assert code == 2 and "Traceback" not in err and needle in err


# -- figure formats ---------------------------------------------------------------------------------


@pytest.mark.parametrize("command", ["campbell", "vehicle"])
@pytest.mark.parametrize("ext", ["png", "pdf", "svg"])
def test_campbell_and_vehicle_write_the_format_of_the_extension(tmp_path, command, ext):
    out = tmp_path / f"c.{ext}"
    code, _stdout, err = run_cli([command, "--out", str(out), "--json"])
    assert code == 0, err
    assert figure_kind(out) == ext.lower()
    assert sorted(p.name for p in tmp_path.iterdir()) == [out.name]  # no temporary file left
    assert oct(out.stat().st_mode & 0o777) == "0o644"


@pytest.mark.parametrize("ext", ["png", "pdf", "svg", "PDF", "Svg"])
def test_plot_writes_the_format_of_the_extension(tmp_path, nc_file, ext):
    out = tmp_path / f"p.{ext}"
    code, _, err = run_cli(["plot", str(nc_file), "v", "M_e", "--out", str(out)])
    assert code == 0, err
    assert figure_kind(out) == ext.lower()  # the extension's case does not matter


@pytest.mark.parametrize("argv", [["campbell"], ["plot", "{nc}", "v"], ["vehicle"]])
@pytest.mark.parametrize("name", ["c.jpg", "c.eps", "c"])
def test_other_figure_extensions_are_bad_input(tmp_path, nc_file, argv, name):
    out = tmp_path / name
    code, stdout, err = run_cli([a.format(nc=nc_file) for a in argv] + ["--out", str(out)])
    assert code == 2 and stdout == "" and "Traceback" not in err
    assert ".png, .pdf, .svg" in err and str(out) in err
    assert not out.exists()


# -- temporary files of killed writers ---------------------------------------------------------------

_KILLED_WRITER = """
import sys, time
from raildrive.io._atomic import atomic_output
with atomic_output(sys.argv[1]) as tmp:
    tmp.write_bytes(b"half a result" * 1000)
    print(tmp, flush=True)
    time.sleep(60)
"""


def test_a_writer_killed_with_sigkill_leaves_a_temporary_that_the_next_write_removes(tmp_path):
    target = tmp_path / "result.nc"
    proc = subprocess.Popen([sys.executable, "-c", _KILLED_WRITER, str(target)], stdout=subprocess.PIPE, text=True)
    try:
        tmp = Path(proc.stdout.readline().strip())
        assert tmp.is_file() and tmp.parent == tmp_path
        assert tmp.name.startswith(f".result.nc.{_atomic.TEMP_MARK}-") and f"-{proc.pid}." in tmp.name
        # a second writer while the first is alive leaves its temporary alone
        with atomic_output(tmp_path / "other.txt") as mine:
            mine.write_text("x", encoding="utf-8")
        assert tmp.is_file()
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        proc.stdout.close()
    assert tmp.is_file() and not target.exists()  # what kill -9 leaves: the temporary, no result
    make_result(fast=False).save(target)  # the next write into the folder (raildrive run does this)
    assert not tmp.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["other.txt", "result.nc"]


def test_only_dead_writers_of_this_host_are_cleaned(tmp_path):
    done = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True)
    dead_pid = int(done.stdout)  # a process that has exited (its pid is not reused within this test)
    mine = temporary_prefix("a.nc")  # this process: alive
    host = mine.split(f"{_atomic.TEMP_MARK}-", 1)[1].rsplit("-", 1)[0]
    files = {
        "dead": f".a.nc.{_atomic.TEMP_MARK}-{host}-{dead_pid}.abc123.tmp",
        "alive": f"{mine}def456.tmp",
        "parent": f".a.nc.{_atomic.TEMP_MARK}-{host}-{os.getppid()}.ghi789.tmp",
        "other-host": f".a.nc.{_atomic.TEMP_MARK}-elsewhere-{dead_pid}.jkl012.tmp",
        "not-ours": ".a.nc.x1y2z3.tmp",  # another program's (or an older raildrive's) name: never touched
        "user-file": "notes.tmp",
    }
    for name in files.values():
        (tmp_path / name).write_text("x", encoding="utf-8")
    removed = remove_stale_temporaries(tmp_path)
    assert [p.name for p in removed] == [files["dead"]]
    left = sorted(p.name for p in tmp_path.iterdir())
    assert left == sorted(n for k, n in files.items() if k != "dead")


def test_the_figure_label_check_finds_an_unlabelled_axis(tmp_path):
    # the check the reproductions' figures go through (cli_helpers.unlabelled_axes), on hand-made figures
    from matplotlib.figure import Figure

    from cli_helpers import unlabelled_axes

    fig = Figure()
    top, bottom = fig.subplots(2, 1)  # separate x axes: both need an x label
    for ax in (top, bottom):
        ax.plot([0, 1], [0, 1])
        ax.set_ylabel("torque [N·m]")
    bottom.set_xlabel("time [s]")
    fig.suptitle("two panels")
    fig.savefig(tmp_path / "a.png")
    assert unlabelled_axes(fig) == ["two panels: axes 0 x"]

    shared = Figure()
    top, bottom = shared.subplots(2, 1, sharex=True)  # the top panel's x tick labels are hidden
    for ax in (top, bottom):
        ax.plot([0, 1], [0, 1])
        ax.set_ylabel("v [km/h]")
    bottom.set_xlabel("time [s]")
    shared.savefig(tmp_path / "b.png")
    assert unlabelled_axes(shared) == []
