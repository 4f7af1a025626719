"""Sweeps of many runs on dask.distributed (sphysics2d.sweep, sphysics2d sweep).

Short variants of the coarse granular collapse (1 496 particles, a few
hundred steps each) on a LocalCluster of two single-threaded worker
processes: the table, the settings as each run stored them, the same
results as the runs made one by one; a run whose process is killed and one
whose sweep is stopped continue from their checkpoints and end with the
files of an uninterrupted run; invalid values and guards are recorded
while the rest finish; a bad sweep file is refused naming file, key and
value.
"""

from __future__ import annotations

import filecmp
import json
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("distributed")
pd = pytest.importorskip("pandas")

from sphysics2d import cli, sweep  # noqa: E402
from sphysics2d.sweep import SweepError  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
CASE = "granular_collapse_lajeunesse_coarse"
CASE_FILE = REPO / "cases" / f"{CASE}.toml"
#: every run: 0.03 s, a frame (and a checkpoint) every 0.005 s
BASE = {"run.tmax": 0.03, "run.out": 0.005}


def sweep_text(body: str, case: str = CASE, head: str = "",
               base: dict = BASE) -> str:
    sets = "\n".join(f'"{k}" = {v}' for k, v in base.items())
    return (f'[sweep]\ncase = "{case}"\n{head}\n[set]\n{sets}\n\n{body}\n')


def write(tmp_path: Path, body: str, name: str = "s.toml", **kw) -> Path:
    path = tmp_path / name
    path.write_text(sweep_text(body, **kw))
    return path


def env_with_package() -> dict:
    """The environment of a child ``python -m sphysics2d`` that imports this
    source tree's package, as the test does."""
    pkg = str(Path(sweep.__file__).resolve().parents[1])
    path = os.environ.get("PYTHONPATH", "")
    return dict(os.environ, PYTHONPATH=pkg + (os.pathsep + path if path else ""))


@pytest.fixture(scope="module")
def scheduler():
    """A LocalCluster of two worker processes of one thread, shared by the
    tests that give its address.  A task whose worker dies fails at once
    (allowed-failures 0), so that a test can see the lost worker recorded."""
    import dask
    from distributed import LocalCluster

    with dask.config.set({"distributed.scheduler.allowed-failures": 0}):
        cluster = LocalCluster(n_workers=2, threads_per_worker=1,
                               processes=True, dashboard_address=None,
                               env={"OMP_NUM_THREADS": "1", "PYTHONPATH":
                                    env_with_package()["PYTHONPATH"]})
    yield cluster.scheduler_address
    cluster.close()


def run_alone(out: Path, sets: dict) -> Path:
    """The run made by itself, with ``sphysics2d run``."""
    args = ["run", str(CASE_FILE), "-o", str(out), "-q", "--threads", "1",
            "--format", "sphysics,hdf5"]
    for k, v in {**BASE, **sets}.items():
        args += ["--set", f"{k}={v}"]
    assert cli.main(args) == cli.EXIT_OK
    return out


def same_files(a: Path, b: Path) -> None:
    def names(d):
        return sorted(n for n in os.listdir(d) if n.startswith("PART_")
                      or n in ("EPART", "DT", "ENERGY", "RESTART"))
    assert names(a) == names(b) and "EPART" in names(a) and len(names(a)) > 5
    for n in names(a):
        assert filecmp.cmp(a / n, b / n, shallow=False), n
    import sphysics2d

    da, db = sphysics2d.load(a), sphysics2d.load(b)
    assert np.array_equal(da["time"], db["time"])
    for key in ("x", "z", "u", "w", "rho", "p"):
        assert np.array_equal(da[key], db[key]), key


def record(rundir: Path) -> dict:
    try:
        return json.loads((rundir / "sweep_run.json").read_text())
    except (OSError, ValueError):
        return {}


def attempts_in_log(rundir: Path) -> int:
    return (rundir / "run.log").read_text().count("# sphysics2d sweep: attempt")


# ---------------------------------------------------------------- the table

@pytest.mark.slow
def test_four_variants_applied_and_equal_to_runs_made_alone(tmp_path,
                                                            scheduler):
    """A grid of a case key and a solver option: four rows, each run's
    stored options carry its values, and the results are those of the runs
    made one by one.  One run's process is killed after its first
    checkpoint: the retry continues it, and it ends the same all the same."""
    path = write(tmp_path, """
[grid]
"phase.glass_beads.mu_s" = [0.3, 0.45]
cfl = [0.15, 0.2]

[extract]
front = [0.01, 0.02, 0.03]
runout = true
final_height = true
energy = [0.02]
""")
    out = tmp_path / "sweep"
    killed = {}

    def kill_one():
        """SIGKILL the first run's process found past its first PART file."""
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and not killed:
            for d in out.glob("mu_s=*"):
                rec = record(d)
                summary = d / "run_summary.json"
                if (rec.get("pid") and (d / "checkpoint.npz").exists()
                        and summary.exists()
                        and json.loads(summary.read_text())["status"]
                        == "running"):
                    try:
                        os.kill(rec["pid"], signal.SIGKILL)
                    except ProcessLookupError:
                        continue
                    killed["dir"] = d
                    break
            time.sleep(0.02)

    killer = threading.Thread(target=kill_one)
    killer.start()
    df = sweep.run(path, output=out, scheduler=scheduler, retries=2,
                   progress=False)
    killer.join()
    assert len(df) == 4
    assert list(df["status"]) == ["finished"] * 4, df["reason"].tolist()
    assert {(r["phase.glass_beads.mu_s"], r["cfl"]) for _, r in df.iterrows()} \
        == {(0.3, 0.15), (0.3, 0.2), (0.45, 0.15), (0.45, 0.2)}
    on_disk = pd.read_csv(out / "results.csv")
    assert list(on_disk["status"]) == ["finished"] * 4
    assert len(pd.read_parquet(out / "results.parquet")) == 4
    assert killed, "no run was caught running to be killed"
    for _, row in df.iterrows():
        d = out / row["run"]
        assert d.name.startswith(f"mu_s={row['phase.glass_beads.mu_s']:g}_"
                                 f"cfl={row['cfl']:g}_")
        summary = json.loads((d / "run_summary.json").read_text())
        assert summary["options"]["mu_s"]["value"] == row[
            "phase.glass_beads.mu_s"]
        assert summary["options"]["cfl"]["value"] == row["cfl"]
        assert summary["threads"] == 1
        assert (d / f"{CASE}.h5").is_file() and (d / "run.log").is_file()
        assert row["steps"] == summary["steps"]["total"] > 100
        expected = 2 if d == killed["dir"] else 1
        assert row["attempts"] == expected == attempts_in_log(d)
        if d == killed["dir"]:
            assert "restarted exactly from" in (d / "run.log").read_text()
        alone = run_alone(tmp_path / "alone" / d.name, {
            "phase.glass_beads.mu_s": row["phase.glass_beads.mu_s"],
            "cfl": row["cfl"]})
        same_files(d, alone)
        got, problems = sweep.extract_quantities(
            alone, sweep.load(path).extract,
            {"x_origin": 0.0, "z_floor": 0.0, "length": 0.0705})
        assert not problems
        for col, value in got.items():
            assert np.isfinite(row[col]) and row[col] == value, col
    # the front moves out as the column collapses
    assert (df["front@0.03"] > df["front@0.01"]).all()
    # the same sweep again: nothing runs (no cluster is even started)
    again = sweep.run(path, output=out, progress=False)
    assert again["reused"].all()
    assert again.drop(columns="reused").equals(df.drop(columns="reused"))


@pytest.mark.parametrize("stop_signal", [signal.SIGINT, signal.SIGTERM],
                         ids=["SIGINT", "SIGTERM"])
def test_a_stopped_sweep_continues_where_it_stopped(tmp_path, scheduler,
                                                    stop_signal):
    """``sphysics2d sweep`` stopped (Ctrl-C's SIGINT, or a batch system's
    SIGTERM) while runs are in progress:
    rerun, the finished runs are not repeated and the others continue from
    their checkpoints, ending with the files of an uninterrupted run.  The
    runs' lengths differ by a factor two or more, so that when one
    finishes, the other in progress (two workers) is far from its end
    whichever two the scheduler started first: further than the two
    seconds a task takes to see the stop."""
    path = write(tmp_path, """
[zip]
"phase.glass_beads.eta_max" = [1000.0, 2000.0, 3000.0]
"run.tmax" = [0.02, 0.15, 0.3]
""", head="retries = 0", base={"run.out": 0.005})
    out = tmp_path / "sweep"
    cmd = [sys.executable, "-m", "sphysics2d", "sweep", str(path), "-o",
           str(out), "--scheduler", scheduler, "--progress-every", "1"]
    proc = subprocess.Popen(cmd, env=env_with_package(),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    deadline = time.monotonic() + 90
    while time.monotonic() < deadline:
        dirs = list(out.glob("eta_max=*"))
        done = [d for d in dirs if record(d).get("outcome") == "finished"]
        going = [d for d in dirs if d not in done
                 and (d / "checkpoint.npz").exists()]
        if done and going:
            break
        assert proc.poll() is None, proc.communicate()
        time.sleep(0.05)
    else:
        proc.kill()
        pytest.fail("no moment with a finished run and one in progress")
    proc.send_signal(stop_signal)
    stdout, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 130, stderr
    assert "continues the sweep" in stderr and "Traceback" not in stderr
    partial = pd.read_csv(out / "results.csv")
    assert len(partial) == 3
    assert set(partial["status"]) <= {"finished", "interrupted", "pending"}
    assert "interrupted" in set(partial["status"])
    finished_before = set(partial.loc[partial["status"] == "finished", "run"])
    assert finished_before
    time.sleep(0.5)   # no run of the stopped sweep is still writing
    # the interrupted runs that left a checkpoint go on from it; a run that
    # was still waiting for a worker starts afresh
    interrupted = set(partial.loc[partial["status"] == "interrupted", "run"])
    continued = {r for r in interrupted if (out / r / "checkpoint.npz").exists()}
    logs = {d.name: (d / "run.log").read_text() for d in out.glob("eta_max=*")}
    rerun = subprocess.run(cmd + ["-q"], env=env_with_package(),
                           capture_output=True, text=True, timeout=120)
    assert rerun.returncode == 0, rerun.stderr
    table = pd.read_csv(out / "results.csv")
    assert list(table["status"]) == ["finished"] * 3
    compared = False
    for _, row in table.iterrows():
        d = out / row["run"]
        if row["run"] in finished_before:
            assert row["reused"]
            assert (d / "run.log").read_text() == logs[row["run"]]
            continue
        assert not row["reused"]
        if row["run"] not in continued:
            continue
        assert "restarted exactly from" in (d / "run.log").read_text()
        if not compared:
            alone = run_alone(tmp_path / "alone", {
                "run.tmax": row["run.tmax"], "run.out": 0.005,
                "phase.glass_beads.eta_max": row["phase.glass_beads.eta_max"]})
            same_files(d, alone)
            compared = True
    assert compared, "no run was continued"


def _still_running(pid: int, wait: float) -> bool:
    """Whether process ``pid`` still runs after up to ``wait`` seconds.  A
    killed process whose parent died stays a zombie until the machine's
    init reaps it, and some containers' init never does: a zombie has
    stopped running, so it counts as gone."""
    deadline = time.monotonic() + wait
    while True:
        try:
            stat = Path(f"/proc/{pid}/stat").read_text()
        except (FileNotFoundError, ProcessLookupError):
            return False
        if stat.rsplit(")", 1)[1].split()[0] in ("Z", "X"):
            return False
        if time.monotonic() > deadline:
            return True
        time.sleep(0.1)


def test_a_lost_worker_is_recorded_and_its_run_continues_later(tmp_path,
                                                               scheduler):
    """The worker process running a run is killed: its run's process dies
    with it, the row says the worker died, the other run finishes; the
    sweep again continues the lost run from its checkpoint."""
    path = write(tmp_path, """
[grid]
"phase.glass_beads.mu_s" = [0.3, 0.4]
""", head="retries = 0")
    out = tmp_path / "sweep"
    lost = {}

    def kill_worker():
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and not lost:
            for d in sorted(out.glob("mu_s=0.3_*")):
                pid = record(d).get("pid")
                if pid and (d / "checkpoint.npz").exists():
                    status = Path(f"/proc/{pid}/status").read_text()
                    worker = int(status.split("PPid:")[1].split()[0])
                    os.kill(worker, signal.SIGKILL)
                    lost.update(dir=d, run=pid)
            time.sleep(0.02)

    killer = threading.Thread(target=kill_worker)
    killer.start()
    df = sweep.run(path, output=out, scheduler=scheduler, progress=False)
    killer.join()
    assert lost, "the run was not caught in progress"
    assert list(df["status"]) == ["failed", "finished"]
    assert df["reason"][0].startswith("the worker running it died")
    assert not _still_running(lost["run"], wait=10.0), \
        "the run's process outlived its worker"
    again = sweep.run(path, output=out, scheduler=scheduler, progress=False)
    assert list(again["status"]) == ["finished"] * 2
    assert list(again["reused"]) == [False, True]
    assert "restarted exactly from" in (lost["dir"] / "run.log").read_text()


def test_invalid_value_and_guard_are_recorded_the_rest_finish(tmp_path,
                                                              scheduler):
    path = write(tmp_path, """
[[variant]]
"run.cfl" = -1.0

[[variant]]
"run.variable_dt" = false
"run.dt" = 0.002

[[variant]]
"run.cfl" = 0.2

[extract]
runout = true
""")
    out = tmp_path / "sweep"
    df = sweep.run(path, output=out, scheduler=scheduler, progress=False)
    assert list(df["status"]) == ["invalid", "stopped", "finished"]
    bad, guard, good = (df.iloc[i] for i in range(3))
    assert "run.cfl=-1" in bad["reason"] and "must be > 0" in bad["reason"]
    assert np.isnan(bad["runout"])
    assert guard["guard"] == "density" and 'guard "density"' in guard["reason"]
    assert np.isnan(guard["runout"])
    assert good["reason"] == "" and good["runout"] > 0.07
    assert df["run.variable_dt"].isna().tolist() == [True, False, True]
    # a rerun keeps every outcome: nothing runs again
    again = sweep.run(path, output=out, progress=False)
    assert again["reused"].all() and list(again["status"]) == list(df["status"])


@pytest.mark.slow
def test_bundled_example_and_its_plot(tmp_path):
    """``sphysics2d sweep cases/sweep_example.toml -o DIR`` (shortened) on
    the default LocalCluster, then ``sphysics2d plot-sweep``."""
    out = tmp_path / "example"
    proc = subprocess.run(
        [sys.executable, "-m", "sphysics2d", "sweep",
         str(REPO / "cases" / "sweep_example.toml"), "-o", str(out),
         "--workers", "2", "--set", "run.tmax=0.02", "--set", "run.out=0.01"],
        env=env_with_package(), capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert "4 runs: 4 finished" in proc.stdout
    assert "on a LocalCluster of 2 worker(s)" in proc.stderr
    assert "4 of 4 runs done" in proc.stderr
    table = pd.read_csv(out / "results.csv")
    assert len(table) == 4 and set(table["status"]) == {"finished"}
    assert (out / "sweep.log").read_text().count("runs done") >= 4
    png = tmp_path / "runout.png"
    assert cli.main(["plot-sweep", str(out / "results.csv"), "--x",
                     "phase.glass_beads.mu_s", "--y", "runout", "--hue",
                     "phase.glass_beads.eta_max", "-o", str(png)]) == 0
    assert png.stat().st_size > 1000
    assert cli.main(["plot-sweep", str(out), "--x", "phase.glass_beads.mu_s,"
                     "phase.glass_beads.eta_max", "--y", "final_height"]) == 0
    assert list(out.glob("final_height_vs_*.png"))


def test_plot_sweep_errors(tmp_path, capsys):
    table = tmp_path / "results.csv"
    pd.DataFrame({"a": [1, 2], "q": [0.1, 0.2],
                  "status": ["finished"] * 2}).to_csv(table, index=False)
    assert cli.main(["plot-sweep", str(table), "--x", "b", "--y", "q"]) == 2
    assert "--x b: no such column" in capsys.readouterr().err
    assert cli.main(["plot-sweep", str(tmp_path / "none.csv"), "--x", "a",
                     "--y", "q"]) == 2
    assert "no such results table" in capsys.readouterr().err


# ---------------------------------------------------------------- bad files

@pytest.mark.parametrize("body,head,message", [
    ('[grid]\ncfl = [0.1]', 'wrokers = 2',
     r"s.toml: \[sweep\]: unknown key 'wrokers' = 2"),
    ('[grid]\ncfl = [0.1]\n[extrct]\nrunout = true', '',
     r"s.toml: unknown table or key 'extrct'"),
    ('[grid]\n"phase.glass_beads.mu_z" = [0.3, 0.4]', '',
     r"s.toml: \[grid\] key 'phase.glass_beads.mu_z' = \[0.3, 0.4\]: "
     r"unknown key 'mu_z' of \[\[phase\]\]"),
    ('[grid]\n"phase.sand.mu_s" = [0.3]', '',
     r"s.toml: \[grid\] key 'phase.sand.mu_s' = \[0.3\]: the case has no "
     r"\[\[phase\]\] 'sand' \(it has 1: glass_beads"),
    ('[grid]\ncfll = [0.1, 0.2]', '',
     r"s.toml: \[grid\] key 'cfll' = \[0.1, 0.2\]: no solver option 'cfll'"),
    ('[[variant]]\nkernal = "wendland"', '',
     r"s.toml: \[\[variant\]\] 1 key 'kernal' = \"wendland\": no solver "
     r"option 'kernal'"),
    ('[grid]\n"phase.glass_beads.mu_s" = []', '',
     r"s.toml: \[grid\] key 'phase.glass_beads.mu_s' = \[\]: an empty list "
     r"gives no run"),
    ('[grid]', '', r"s.toml: \[grid\] is empty"),
    ('', '', r"s.toml: no runs: give a \[grid\]"),
    ('[zip]\ncfl = [0.1, 0.2]\nalpha = [0.1]', '',
     r"s.toml: \[zip\]: the lists must be of one length; they are cfl 2, "
     r"alpha 1"),
    ('[grid]\n"run.tmax" = [0.1, 0.2]', '',
     r"s.toml: \[grid\] key 'run.tmax' = \[0.1, 0.2\]: it is in \[set\] too"),
    ('[grid]\ncfl = 0.1', '', r"s.toml: \[grid\] key 'cfl' = 0.1: must be a "
     r"list of values"),
    ('[grid]\ncfl = [0.1]\n[extract]\nfunctions = ["nomodule_xyz:f"]', '',
     r"s.toml: \[extract\] functions 'f' = \"nomodule_xyz:f\": cannot "
     r"import it: ModuleNotFoundError"),
    ('[grid]\ncfl = [0.1]\n[extract]\nfront = ["soon"]', '',
     r"s.toml: \[extract\] key 'front' = \[\"soon\"\] \(item 1 = \"soon\"\): "
     r"must be a finite number"),
    ('[grid]\ncfl = [0.1]', 'workers = 0',
     r"s.toml: \[sweep\] key 'workers' = 0: must be at least 1"),
])
def test_bad_sweep_files_name_file_key_and_value(tmp_path, capsys, body,
                                                 head, message):
    path = write(tmp_path, body, head=head)
    with pytest.raises(SweepError, match=message):
        sweep.load(path)
    assert cli.main(["sweep", str(path), "-o", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err
    assert __import__("re").search(message, err), err
    assert not (tmp_path / "o").exists()


def test_bad_case_and_original_case_files(tmp_path, capsys):
    path = write(tmp_path, "[grid]\ncfl = [0.1]", case="no_such_case")
    with pytest.raises(SweepError, match=r"s.toml: \[sweep\] key 'case' = "
                       r"\"no_such_case\": no such case file"):
        sweep.load(path)
    # an original case file takes solver options only
    text = ('[sweep]\ncase = "dambreak_box"\n[grid]\n"run.tmax" = [0.1]\n')
    (tmp_path / "o.toml").write_text(text)
    with pytest.raises(SweepError, match=r"o.toml: \[grid\] key 'run.tmax' = "
                       r"\[0.1\]: dotted names are the keys of a TOML case"):
        sweep.load(tmp_path / "o.toml")
    (tmp_path / "t.toml").write_text("[sweep\n")
    assert cli.main(["sweep", str(tmp_path / "t.toml")]) == 2
    assert "t.toml: not TOML" in capsys.readouterr().err
    assert cli.main(["sweep", str(tmp_path / "none.toml")]) == 2
    assert "none.toml: no such sweep file" in capsys.readouterr().err


def test_a_scheduler_that_does_not_answer(tmp_path, capsys):
    with socket.socket() as s:          # a port nothing listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    address = f"tcp://127.0.0.1:{port}"
    path = write(tmp_path, "[grid]\ncfl = [0.1]",
                 head=f'scheduler = "{address}"\nconnect_timeout = 1')
    t0 = time.monotonic()
    with pytest.raises(SweepError, match=rf"s.toml: \[sweep\] key 'scheduler'"
                       rf" = '{address}': no Dask scheduler answered within "
                       r"1 s"):
        sweep.run(path, output=tmp_path / "o", progress=False)
    assert time.monotonic() - t0 < 30
    assert cli.main(["sweep", str(path), "--scheduler", address,
                     "--connect-timeout", "1", "-o", str(tmp_path / "o")]) == 2
    assert f"--scheduler '{address}': no Dask scheduler answered" in \
        capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_missing_dask_names_the_extra(tmp_path, monkeypatch, capsys):
    path = write(tmp_path, "[grid]\ncfl = [0.1]")
    monkeypatch.setitem(sys.modules, "distributed", None)
    with pytest.raises(sweep.SweepDependencyError,
                       match=r"pip install 'sphysics2d\[sweep\]'"):
        sweep.run(path, output=tmp_path / "o", progress=False)
    assert cli.main(["sweep", str(path), "-o", str(tmp_path / "o")]) == 1
    assert "pip install 'sphysics2d[sweep]'" in capsys.readouterr().err


def test_run_names_and_commands():
    sw = sweep.load({"sweep": {"case": CASE},
                     "grid": {"phase": {"glass_beads": {"mu_s": [0.3]}},
                              "kernel": ["wendland"]},
                     "set": {"run.variable_dt": True}})
    assert sw.parameters == ["phase.glass_beads.mu_s", "kernel"]
    name = sweep.run_name(sw.runs[0], "0123456789abcdef")
    assert name == "mu_s=0.3_kernel=wendland_01234567"
    words = sweep.run_command(sw, sw.runs[0], "/x")
    assert words[:4] == ["sphysics2d", "run", str(sw.case_path), "-o"]
    assert "--restart=auto" in words and words[words.index("--threads") + 1] \
        == "1"
    sets = [words[i + 1] for i, w in enumerate(words) if w == "--set"]
    assert sets == ["run.variable_dt=true", "phase.glass_beads.mu_s=0.3",
                    "kernel=wendland"]


# ------------------------------------------------------- any list of tasks

def test_map_tasks_keeps_the_order_and_isolates_failures(scheduler):
    import math

    seen = []
    got = sweep.map_tasks(math.sqrt, [16.0, 9.0, -1.0, 4.0],
                          scheduler=scheduler, progress=seen.append)
    assert got[:2] == [4.0, 3.0] and got[3] == 2.0
    assert isinstance(got[2], ValueError)
    assert seen == got


def test_report_accuracy_on_a_scheduler_that_does_not_answer(tmp_path,
                                                             capsys):
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    rc = cli.main(["report", "accuracy", "-o", str(tmp_path), "--scheduler",
                   f"tcp://127.0.0.1:{port}", "--connect-timeout", "1"])
    err = capsys.readouterr().err
    if "validation data are not at" in err:
        pytest.skip("needs ../shared/data")
    assert rc == 2
    assert f"--scheduler 'tcp://127.0.0.1:{port}': no Dask scheduler" in err


def test_an_interrupt_does_not_print_distributeds_cancel_traceback():
    """distributed's `sync` may fail in its `cancel` callback when Ctrl-C
    comes before its future exists; the sweep drops that one record from
    tornado's log and keeps every other."""
    import logging

    src = ("def cancel():\n"
           "    if future is not None:\n"
           "        pass\n"
           "    future = None\n")
    where = {}
    exec(compile(src, str(Path("site-packages") / "distributed" / "utils.py"),
                 "exec"), where)
    try:
        where["cancel"]()
    except NameError:
        bug = sys.exc_info()
    try:
        raise ValueError("a real fault")
    except ValueError:
        real = sys.exc_info()
    quiet = sweep._DistributedCancelNoise()

    def record(exc_info):
        return logging.LogRecord("tornado.application", logging.ERROR, "f", 1,
                                 "Exception in callback", None, exc_info)

    assert not quiet.filter(record(bug))
    assert quiet.filter(record(real))
    assert quiet.filter(record(None))


def test_ctrl_c_waits_for_the_loops_own_check():
    """SIGINT (or SIGTERM) during the wait only sets the stop flag (a Dask call in
    progress is not interrupted); the loop's check raises it, and the
    previous handler is back afterwards."""
    before = signal.getsignal(signal.SIGINT)
    before_term = signal.getsignal(signal.SIGTERM)
    stop = sweep._StopRequest()
    stop.install()
    try:
        stop.check()                       # nothing asked yet
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(0.05)                   # the handler runs here, no raise
        assert stop.requested
        with pytest.raises(KeyboardInterrupt):
            stop.check()
    finally:
        stop.uninstall()
    assert signal.getsignal(signal.SIGINT) is before
    assert signal.getsignal(signal.SIGTERM) is before_term
