"""Progress between output frames, and the messages around a run."""

import subprocess
import sys

import pytest

from conftest import REPO
from sphysics2d.simulation import Simulation

CASE = REPO / "cases" / "dambreak_box.txt"


def test_progress_callbacks_come_between_frames():
    sim = Simulation.from_sphysics_case(CASE, tmax=0.01, out=1.0)
    events = []
    sim.run(callback=lambda s, e: events.append((e, s.itime)),
            progress_every=1e-4)
    progress = [step for e, step in events if e == "progress"]
    assert len(progress) >= 3            # no frame falls due before tmax
    assert progress == sorted(progress) and progress[0] < sim.itime
    assert events[-1][0] == "done"


def test_a_paused_run_gives_the_same_bits():
    a = Simulation.from_sphysics_case(CASE, tmax=0.005, out=1.0)
    b = Simulation.from_sphysics_case(CASE, tmax=0.005, out=1.0)
    a.run()
    b.run(callback=lambda s, e: None, progress_every=1e-5)
    assert a.itime == b.itime
    assert (a.state_array() == b.state_array()).all()


def run_cli(*args, cwd):
    return subprocess.run([sys.executable, "-m", "sphysics2d", "run", str(CASE),
                           *args], capture_output=True, text=True, cwd=cwd,
                          stdin=subprocess.DEVNULL, timeout=300)


def test_a_log_gets_progress_lines_and_the_summary_its_own(tmp_path):
    proc = run_cli("-o", str(tmp_path / "r"), "--until", "0.01",
                   "--progress-every", "0.01", "--no-checkpoint", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    lines = [ln for ln in proc.stderr.splitlines() if ln.startswith("sphysics2d: t = ")]
    assert lines and all("of 0.01 s" in ln and "step" in ln for ln in lines)
    summary = proc.stdout.strip().splitlines()
    assert len(summary) == 1 and summary[0].startswith("dambreak_box: 5123 particles")
    # and the run's summary file beside its outputs
    import json
    record = json.loads((tmp_path / "r" / "run_summary.json").read_text())
    assert record["status"] == "finished" and record["options"]["kernel"]["name"] == "wendland"


def test_until_past_tmax_is_said(tmp_path):
    proc = run_cli("-o", str(tmp_path / "r"), "--until", "99", "--set",
                   "tmax=0.002", "--no-checkpoint", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert "--until 99 is past the case's tmax = 0.002 s" in proc.stderr


def test_threads_chosen_by_speed_unless_fixed(tmp_path):
    import json
    from sphysics2d.core import threads
    if not threads()[1]:
        pytest.skip("core built without OpenMP")
    for extra, adaptive in (((), True), (("--fixed-threads",), False)):
        out = tmp_path / ("fixed" if extra else "chosen")
        proc = run_cli("-o", str(out), "--until", "0.01", "--threads", "2",
                       "--no-checkpoint", *extra, cwd=tmp_path)
        assert proc.returncode == 0, proc.stderr
        record = json.loads((out / "run_summary.json").read_text())
        assert record["threads"] == 2
        choice = record["thread_choice"]
        assert choice["max"] == 2 and choice["adaptive"] is adaptive
        if adaptive:    # the chooser's probe starts on one thread
            assert "1" in choice["seconds_on"]
            assert set(choice["seconds_on"]) <= {"1", "2"}
        else:
            assert set(choice["seconds_on"]) == {"2"}
