"""The figure process of `tipcli run` (tipcli/output/figure_process.py): the same figures as drawn
in the process itself, a failure named, and no process left behind however the run ends."""
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tests.helpers import ctrl_c_default
from tipcli.output.figure_process import SHARES, shares
from tipcli.output.plots import RUN_FIGURES

SCEN = Path(__file__).resolve().parent.parent / "scenarios"
pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux") or (os.cpu_count() or 1) < 2,
                                reason="the figure process is used on Linux with two or more cores")


def tipcli(*args, figure_process=True, cwd=None):
    env = {**os.environ, "TIPCLI_FIGURE_PROCESS": "1" if figure_process else "0"}
    return subprocess.run([sys.executable, "-m", "tipcli", *map(str, args)], capture_output=True, text=True,
                          env=env, cwd=cwd, timeout=300)


def test_the_figure_process_draws_the_same_figures_as_the_run_itself(tmp_path):
    outs = {}
    for forked in (True, False):
        out = tmp_path / ("forked" if forked else "here")
        res = tipcli("run", SCEN / "fucus.toml", "--out", out, "--progress", "none", "--set", "stop.t_end=0.5",
                     figure_process=forked)
        assert res.returncode == 0, res.stderr
        outs[forked] = out
    for name in ("shape.png", "curvature.png", "convergence.png"):
        a, b = (outs[True] / name).read_bytes(), (outs[False] / name).read_bytes()
        assert a[:8] == b"\x89PNG\r\n\x1a\n" and len(a) > 10_000
        assert a == b, name  # same data, same code: the same pixels
    summary = json.loads((outs[True] / "summary.json").read_text())
    assert "output_problems" not in summary


def test_the_figure_processes_share_the_figures_out():
    for groups in SHARES.values():
        names = [name for share in groups for name in share]
        assert sorted(names) == sorted(RUN_FIGURES)  # each figure drawn once, by one process
    assert len(shares(2)) == 1 and len(shares(8)) == 2


def _with_run_figures(tmp_path, body: str) -> subprocess.CompletedProcess:
    """Run ``body`` in a fresh process after ``data``, a short fucus run's figure data, is made
    (``sys.argv[2]``: ``tmp_path``)."""
    code = ("import os, signal, sys\nfrom pathlib import Path\n"
            "from tipcli.scenario import load_scenario\nfrom tipcli.scenario.build import build\n"
            "from tipcli.running.loop import simulate\nfrom tipcli.output.plots import run_figures\n"
            "from tipcli.output.figure_process import FigureProcess, FigureProcesses, SHARES\n"
            "built = build(load_scenario(Path(sys.argv[1]), ['stop.t_end=0.5']))\n"
            "data = run_figures(built, simulate(built))\n" + body)
    res = subprocess.run([sys.executable, "-c", code, str(SCEN / "fucus.toml"), str(tmp_path)], capture_output=True,
                         text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    return res


def test_two_figure_processes_draw_what_one_draws(tmp_path):
    """The split used on four cores or more, run here: the same files as one process draws."""
    res = _with_run_figures(tmp_path, "for k in (1, 2):\n"
                                      "    out = Path(sys.argv[2]) / str(k); out.mkdir()\n"
                                      "    print(k, FigureProcesses(SHARES[k]).draw(data, out))\n")
    assert res.stdout.split("\n")[:2] == ["1 []", "2 []"]
    for name in RUN_FIGURES:
        assert (tmp_path / "1" / name).read_bytes() == (tmp_path / "2" / name).read_bytes(), name


def _script(tmp_path, body: str) -> subprocess.CompletedProcess:
    code = ("import os, sys, signal\n"
            "from pathlib import Path\n"
            "from tipcli.output.figure_process import FigureProcess\n" + body)
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, cwd=tmp_path)


def test_a_figure_process_that_cannot_draw_names_the_failure(tmp_path):
    res = _script(tmp_path, "fp = FigureProcess()\n"
                            "print(fp.draw('not figure data', Path('.')))\n")
    assert res.returncode == 0, res.stderr
    assert res.stdout.startswith('["figures not written: AttributeError')


def test_figures_a_killed_figure_process_could_not_be_given_are_drawn_here(tmp_path):
    """A figure process killed from outside before the figures reach it (another SIGKILL, the
    out-of-memory killer): the parent draws them itself, the same files."""
    res = _with_run_figures(tmp_path, "for killed in (False, True):\n"
                                      "    fp = FigureProcess()\n"
                                      "    if killed:\n"
                                      "        os.kill(fp.pid, signal.SIGKILL)\n"
                                      "        os.waitid(os.P_PID, fp.pid, os.WEXITED | os.WNOWAIT)\n"
                                      "    out = Path(sys.argv[2]) / str(killed); out.mkdir()\n"
                                      "    print(killed, fp.draw(data, out), fp.pid)\n")
    assert res.stdout.split("\n")[:2] == ["False [] None", "True [] None"]  # drawn, and the child reaped
    for name in RUN_FIGURES:
        assert (tmp_path / "True" / name).read_bytes() == (tmp_path / "False" / name).read_bytes(), name


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat", encoding="ascii") as fh:
            return fh.read().rsplit(")", 1)[1].split()[0] not in ("Z", "X")
    except FileNotFoundError:
        return False


def _gone_within(pid: int, seconds: float = 60.0) -> bool:
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        if not _alive(pid):
            return True
        time.sleep(0.05)
    return False


def test_an_unused_figure_process_is_killed_and_reaped(tmp_path):
    res = _script(tmp_path, "fp = FigureProcess(); pid = fp.pid; fp.close()\n"
                            "print(pid, os.path.exists(f'/proc/{pid}'))\n")
    assert res.returncode == 0, res.stderr
    pid, exists = res.stdout.split()
    assert exists == "False"  # reaped, not a zombie


def test_the_figure_process_dies_with_its_parent_even_on_sigkill(tmp_path):
    res = _script(tmp_path, "fp = FigureProcess(); print(fp.pid, flush=True)\n"
                            "os.kill(os.getpid(), signal.SIGKILL)\n")
    assert res.returncode == -signal.SIGKILL
    assert _gone_within(int(res.stdout.split()[0]))


def _children(pid: int) -> list:
    try:
        with open(f"/proc/{pid}/task/{pid}/children", encoding="ascii") as fh:
            return [int(c) for c in fh.read().split()]
    except FileNotFoundError:
        return []


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_an_interrupt_of_the_process_group_draws_the_figures_and_leaves_no_figure_process(tmp_path, sig):
    """A terminal's Ctrl-C reaches the whole process group; so does the SIGTERM of ``timeout``
    or of a batch system ending a job. The figure processes ignore both: the interrupted run's
    last state is written, figures included."""
    out = tmp_path / "int"
    proc = subprocess.Popen([sys.executable, "-m", "tipcli", "run", str(SCEN / "fucus.toml"), "--out", str(out),
                             "--set", "stop.t_end=100", "--progress", "plain"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, preexec_fn=ctrl_c_default,
                            start_new_session=True, env={**os.environ, "TIPCLI_FIGURE_PROCESS": "1"})
    for line in proc.stderr:  # wait for the first step, however busy the machine is
        if line.startswith("  t="):
            break
    children = _children(proc.pid)
    assert len(children) == len(shares())  # the figure processes, importing matplotlib or waiting for the figures
    os.killpg(proc.pid, sig)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert "Traceback" not in err and "could not write" not in err
    assert all(_gone_within(c) for c in children)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "interrupted" and not summary.get("output_problems")
    assert all((out / name).stat().st_size > 0 for name in ("shape.png", "curvature.png", "convergence.png"))


def test_only_a_run_that_draws_figures_forks_early():
    from tipcli.launch import draws_figures

    assert draws_figures(["run", "a.toml"]) and draws_figures(["run", "a.toml", "--out", "x", "--accuracy", "1e-4"])
    assert not draws_figures([]) and not draws_figures(["check", "a.toml"]) and not draws_figures(["--help"])
    assert not draws_figures(["run", "a.toml", "--no-plots"]) and not draws_figures(["run", "-h"])
    assert not draws_figures(["sweep", "run"])  # "run" is not the command here


def test_the_entry_point_imports_no_numpy_before_the_fork():
    """Each process imports NumPy itself: the entry point forks the figure process (for a run
    that draws figures) with only the standard library and tipcli's light helpers loaded, whatever
    the environment asks of the BLAS threads."""
    code = ("import sys\nfrom tipcli.launch import early_figure_process\n"
            "from tipcli.common.processes import one_blas_thread_unless_set\n"
            "one_blas_thread_unless_set()\n"
            "early = early_figure_process(sys.argv[1:])\n"
            "print(early is not None, 'numpy' in sys.modules)\n"
            "early is None or early.close()\n")
    forks = len(os.sched_getaffinity(0)) > 1
    quiet = {k: v for k, v in os.environ.items() if k not in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS",
                                                              "MKL_NUM_THREADS")}
    cases = ((["check", "a.toml"], {}, "False False"), (["run", "a.toml", "--no-plots"], {}, "False False"),
             (["run", "a.toml"], {}, f"{forks} False"),
             (["run", "a.toml"], {"OPENBLAS_NUM_THREADS": "2"}, f"{forks} False"))
    for args, blas, expected in cases:
        res = subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True, timeout=120,
                             env={**quiet, **blas, "TIPCLI_FIGURE_PROCESS": "1"})
        assert res.returncode == 0, res.stderr
        assert res.stdout.strip() == expected, (args, blas)


@pytest.mark.parametrize("args", [["run", "missing.toml"], ["run", "--progress", "sideways", "missing.toml"]])
def test_a_run_that_fails_before_it_starts_leaves_no_early_figure_process(tmp_path, args):
    """The entry point forks the figure process before the command line is parsed; a run refused
    by its own checks or by the parser dismisses it (killed and reaped), and writes nothing."""
    code = ("import os, sys\nsys.argv = ['tipcli', *sys.argv[1:]]\nfrom tipcli.launch import main\n"
            "try:\n    main()\nexcept SystemExit as exc:\n    code = exc.code\n"
            "pid = os.getpid()\n"
            "print(code, open(f'/proc/{pid}/task/{pid}/children').read().split())\n")
    res = subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True, timeout=120,
                         cwd=tmp_path, env={**os.environ, "TIPCLI_FIGURE_PROCESS": "1"})
    assert res.returncode == 0, res.stderr
    code, children = res.stdout.strip().split(" ", 1)
    assert code != "0" and children == "[]"
    assert list(tmp_path.iterdir()) == []


def test_the_figures_are_drawn_by_helpers_and_a_failing_one_is_named(tmp_path):
    """Each figure after the first is drawn by a forked helper (the run has ended: the cores are
    free); a helper whose figure fails says which, and the others are still drawn."""
    code = ("import os, sys\nfrom pathlib import Path\n"
            "from tipcli.output.figure_process import _draw_in_parallel\n"
            "log = Path(sys.argv[1])\n"
            "def draw(share):\n"
            "    with log.open('a') as fh:\n"
            "        fh.write(f'{share[0]} {os.getpid()}\\n')\n"
            "    if share[0] == 'b.png':\n"
            "        raise ValueError('no ink')\n"
            "    return []\n"
            "print(_draw_in_parallel(draw, ('a.png', 'b.png', 'c.png')))\n")
    log = tmp_path / "log.txt"
    res = subprocess.run([sys.executable, "-c", code, str(log)], capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip() == "['b.png not written: ValueError: no ink']"
    drawn = dict(line.split() for line in log.read_text().splitlines())
    assert sorted(drawn) == ["a.png", "b.png", "c.png"] and len(set(drawn.values())) == 3


def test_only_a_figure_process_imports_matplotlib_without_its_property_lists():
    """In a figure process the ``set`` of an artist has neither the property list in its
    docstring nor one keyword per property in its signature, and works the same: its keywords
    and their aliases are read as before. The user's own process keeps both."""
    probe = ("import inspect, sys\n"
             "from tipcli.output import figure_process, plots\n"
             "if sys.argv[1] == 'figure-process':\n"
             "    figure_process._without_setter_docs()\n"
             "plots.load_matplotlib()\n"
             "from matplotlib.lines import Line2D\n"
             "from matplotlib.text import Text\n"
             "line = Line2D([0, 1], [0, 1])\n"
             "line.set(color='red', lw=2.5, ls='--')\n"
             "text = Text(0, 0, 'a')\n"
             "text.set(fontsize=7, c='blue')\n"
             "works = (line.get_color(), line.get_linewidth(), line.get_linestyle(), text.get_fontsize(),"
             " text.get_color()) == ('red', 2.5, '--', 7.0, 'blue')\n"
             "print('Properties:' in (Line2D.set.__doc__ or ''), 'color' in inspect.signature(Line2D.set).parameters,"
             " works)\n")
    seen = {}
    for where in ("figure-process", "user"):
        res = subprocess.run([sys.executable, "-c", probe, where], capture_output=True, text=True, timeout=120)
        assert res.returncode == 0, res.stderr
        seen[where] = res.stdout.strip()
    assert seen == {"figure-process": "False False True", "user": "True True True"}
