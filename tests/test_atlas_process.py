"""xatlas runs in a child process (prt.cook.atlas_process) so that the wheel's rare hang when
an atlas is destroyed cannot stop a cook. What must hold: results are the bytes in-process
xatlas gives; a child that does not finish releasing its atlas is killed and replaced, and
the next job still runs; a job's exception comes back with its traceback; a child killed
between jobs is replaced; a cooker killed outright takes its child with it."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest
import trimesh

from prt.cook import atlas_process, unwrap

JOBS = textwrap.dedent("""
    import time


    class Stuck:
        def __del__(self):
            time.sleep(3600)  # as the xatlas destructor does when it loses a wake-up


    def hang_on_release(value):
        return value * 2, Stuck()


    def double(value):
        return value * 2, None


    def slow_double(value, seconds):
        time.sleep(seconds)
        return value * 2, None


    def fail():
        raise ValueError("a broken mesh")
""")


@pytest.fixture
def jobs_path(tmp_path):
    (tmp_path / "atlas_test_jobs.py").write_text(JOBS)
    return str(tmp_path)


def test_results_match_in_process_xatlas():
    mesh = trimesh.creation.icosphere(subdivisions=3)
    parts = [(mesh.vertices.astype(np.float32), mesh.faces.astype(np.uint32), mesh.vertex_normals.astype(np.float32))]
    arguments = {"arrays": parts, "texels_per_unit": 20.0, "padding": 2}
    here, _ = unwrap._chart_job(**arguments)
    there = atlas_process.run("prt.cook.unwrap:_chart_job", **arguments)
    assert here[:3] == there[:3]
    for ours, theirs in zip(here[3][0], there[3][0]):
        assert ours.dtype == theirs.dtype and ours.tobytes() == theirs.tobytes()


def test_a_hung_release_is_killed_and_the_next_job_runs(jobs_path):
    worker = atlas_process.AtlasProcess(release_timeout=1.0, python_path=[jobs_path])
    try:
        assert worker.run("atlas_test_jobs:hang_on_release", value=21) == 42
        first = worker.pid
        start = time.perf_counter()
        assert worker.run("atlas_test_jobs:double", value=5) == 10
        assert worker.restarts == 1 and worker.pid != first
        assert time.perf_counter() - start < 30.0  # the release timeout, a fresh child and a job
    finally:
        worker.close()


def test_a_failing_job_reports_its_traceback_and_the_child_lives_on(jobs_path):
    worker = atlas_process.AtlasProcess(python_path=[jobs_path])
    try:
        with pytest.raises(atlas_process.AtlasProcessError, match="a broken mesh"):
            worker.run("atlas_test_jobs:fail")
        first = worker.pid
        assert worker.run("atlas_test_jobs:double", value=2) == 4
        assert worker.pid == first and worker.restarts == 0
    finally:
        worker.close()


def test_a_child_killed_between_jobs_is_replaced(jobs_path):
    worker = atlas_process.AtlasProcess(python_path=[jobs_path])
    try:
        assert worker.run("atlas_test_jobs:double", value=1) == 2
        worker.run("atlas_test_jobs:double", value=1)  # waits for the first job's "idle"
        os.kill(worker.pid, 9)
        time.sleep(0.2)
        assert worker.run("atlas_test_jobs:double", value=3) == 6
    finally:
        worker.close()


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as stat:
            return stat.read().split(") ")[1][0] != "Z"
    except FileNotFoundError:
        return False


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="PR_SET_PDEATHSIG is Linux's")
def test_a_cooker_killed_outright_takes_its_hung_child_with_it(jobs_path):
    script = textwrap.dedent(f"""
        import os
        from prt.cook import atlas_process
        worker = atlas_process.AtlasProcess(python_path=[{jobs_path!r}])
        worker.run("atlas_test_jobs:hang_on_release", value=1)
        print(worker.pid, flush=True)
        os._exit(0)  # no atexit, no close(): as if killed
    """)
    result = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    child = int(result.stdout.split()[-1])
    deadline = time.monotonic() + 10.0
    while _alive(child) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not _alive(child)


def test_an_interrupted_job_does_not_answer_the_next_one(jobs_path, tmp_path):
    """Ctrl-C while the cooker waits for a reply: the child is dropped, so its late reply
    cannot be taken for the next job's."""
    (tmp_path / "atlas_test_slow.py").write_text(
        "import time\n\ndef slow(value):\n    time.sleep(2.0)\n    return value, None\n")
    worker = atlas_process.AtlasProcess(python_path=[jobs_path])
    try:
        worker.run("atlas_test_jobs:double", value=0)  # started, so the alarm lands in the wait
        def interrupt(signum, frame):
            raise KeyboardInterrupt

        previous = signal.signal(signal.SIGALRM, interrupt)
        try:
            signal.setitimer(signal.ITIMER_REAL, 0.5)
            with pytest.raises(KeyboardInterrupt):
                worker.run("atlas_test_slow:slow", value=1)
        finally:
            signal.setitimer(signal.ITIMER_REAL, 0)
            signal.signal(signal.SIGALRM, previous)
        assert worker.run("atlas_test_jobs:double", value=7) == 14
    finally:
        worker.close()


def test_jobs_run_at_once_in_children_of_their_own_and_keep_their_order(jobs_path):
    """run_all: results in the calls' order, each child running its own share at the same
    time (two 1 s jobs in well under the 2 s they take one after another), and an
    interrupted run_all kills the children still working instead of waiting for them."""
    workers = [atlas_process.AtlasProcess(python_path=[jobs_path]) for _ in range(2)]
    try:
        calls = [("atlas_test_jobs:double", {"value": value}) for value in range(5)]
        assert atlas_process.run_all(calls, 2, processes=workers) == [0, 2, 4, 6, 8]
        assert atlas_process.run_all(calls, 1, processes=workers) == [0, 2, 4, 6, 8]
        start = time.perf_counter()
        assert atlas_process.run_all([("atlas_test_jobs:slow_double", {"value": 1, "seconds": 1.0})] * 2, 2,
                                     processes=workers) == [2, 2]
        assert time.perf_counter() - start < 1.9
        busy = [worker.pid for worker in workers]

        def interrupt(signum, frame):
            raise KeyboardInterrupt

        previous = signal.signal(signal.SIGALRM, interrupt)
        signal.setitimer(signal.ITIMER_REAL, 0.5)
        start = time.perf_counter()
        try:
            with pytest.raises(KeyboardInterrupt):
                atlas_process.run_all([("atlas_test_jobs:slow_double", {"value": 1, "seconds": 60.0})] * 2, 2,
                                      processes=workers)
        finally:
            signal.setitimer(signal.ITIMER_REAL, 0)
            signal.signal(signal.SIGALRM, previous)
        assert time.perf_counter() - start < 10.0
        for pid in busy:
            with pytest.raises(ChildProcessError):
                os.waitpid(pid, os.WNOHANG)  # reaped: the child is gone
        assert atlas_process.run_all(calls[:2], 2, processes=workers) == [0, 2]  # fresh children take over
    finally:
        for worker in workers:
            worker.close()
