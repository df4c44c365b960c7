"""The Ray executor on a real Ray head started on 127.0.0.1 for this module, real episodes.

One head serves every test here (starting Ray costs seconds); it is stopped at the end and the
module checks that no Ray process is left. Rows are compared with the local executor's, wall
clock columns aside: a row depends on (scenario, method, episode, seed, settings) only.
"""

from __future__ import annotations

import contextlib
import csv
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import pytest

from qgdm_bench.highway.episode import RunSettings, make_player
from qgdm_service.evaluation.store import ResultsStore
from qgdm_service.frontend.driver import run_tasks
from qgdm_service.frontend.executor import Job, LocalExecutor, Task, TaskError
from qgdm_service.frontend.executor_options import ExecutorError, ExecutorOptions, open_executor
from qgdm_service.frontend.ray_executor import RayExecutor
from qgdm_service.frontend.service import ServiceOptions
from qgdm_service.service.embedded import free_loopback_port

RAY = str(Path(sys.executable).parent / "ray")
BIN = Path(sys.executable).parent
WALL = ("decision_ms", "decision_p50_ms", "decision_p99_ms", "wall_s")


@dataclass(frozen=True)
class Head:
    """A Ray head started by this module: its address and its own temporary folder (every
    process of its cluster is it, or a descendant of a process naming it)."""

    address: str
    root: str


def _processes() -> dict[int, tuple[int, bytes]]:
    """pid -> (parent pid, command line) of the live processes (zombies left out)."""
    table = {}
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
            cmdline = (entry / "cmdline").read_bytes().replace(b"\0", b" ")
        except OSError:
            continue
        state, parent = stat.rsplit(")", 1)[1].split()[:2]
        if state != "Z":
            table[int(entry.name)] = (int(parent), cmdline)
    return table


def _cluster(head: Head) -> dict[int, bytes]:
    """The processes of ``head``'s cluster (daemons, workers, actors): pid -> command line.

    Other Ray instances on the machine (another test run's) are not touched: ``ray stop`` would
    stop them all.
    """
    table = _processes()
    members = {pid for pid, (_, cmdline) in table.items() if head.root.encode() in cmdline}
    grown = True
    while grown:
        more = {pid for pid, (parent, _) in table.items() if parent in members} - members
        members |= more
        grown = bool(more)
    return {pid: table[pid][1] for pid in members}


def _actor_pids(head: Head) -> list[int]:
    """Pids of the TaskActor worker processes of ``head``'s cluster running now."""
    return [pid for pid, cmd in _cluster(head).items() if cmd.startswith(b"ray::TaskActor")]


def _stop(head: Head) -> None:
    """End every process of ``head``'s cluster: SIGTERM, then SIGKILL what is left."""
    for sig, wait in ((signal.SIGTERM, 5), (signal.SIGKILL, 10)):
        for pid in _cluster(head):
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, sig)
        deadline = time.monotonic() + wait
        while _cluster(head) and time.monotonic() < deadline:
            time.sleep(0.2)


def _listening(port: int) -> bool:
    try:
        socket.create_connection(("127.0.0.1", port), timeout=1).close()
    except OSError:
        return False
    return True


@pytest.fixture(scope="module")
def ray_head() -> Iterator[Head]:
    """A Ray head with 2 CPUs on 127.0.0.1, in a temporary folder of its own; stopped after the
    module, and checked to leave no process and no listening port behind."""
    port = free_loopback_port()
    head = Head(f"127.0.0.1:{port}", tempfile.mkdtemp(prefix="qgdm-ray-"))
    start = [RAY, "start", "--head", "--node-ip-address", "127.0.0.1", "--port", str(port),
             "--num-cpus", "2", "--include-dashboard=false", "--disable-usage-stats",
             "--temp-dir", head.root]  # fmt: skip
    try:
        subprocess.run(start, check=True, capture_output=True, timeout=120)
        yield head
    finally:
        _stop(head)
        left = _cluster(head)
        shutil.rmtree(head.root, ignore_errors=True)
        assert not left, f"Ray processes left running: {left}"
        assert not _listening(port), f"the Ray head still listens on {port}"


def _job(methods=("qgdm-g", "idm"), episodes=3, seed=5) -> Job:
    settings = RunSettings(scenarios=("merge-2p",), methods=methods, episodes=episodes, seed=seed)
    return Job(settings, ServiceOptions(in_process=True), make_player)


def _fields(record) -> dict:
    return {k: getattr(record, k) for k in record.__struct_fields__ if k not in WALL}


def _rows(results) -> dict[Task, dict]:
    out: dict[Task, dict] = {}
    for task, result in results:
        assert task not in out, f"{task} came back twice"
        (record,) = result.rows
        out[task] = _fields(record)
    return out


def test_a_failing_task_or_worker_fails_the_run_naming_it(ray_head):
    job = _job()
    with RayExecutor(ray_head.address) as executor:
        assert executor.workers == 2
        bad = _job(methods=("best",), episodes=1)
        with pytest.raises(TaskError, match=r"merge-2p / best / episode 0: unknown_method"):
            list(executor.run(bad, bad.settings.tasks()))
        unreachable = Job(job.settings, ServiceOptions(zenoh_config="/nonexistent/z.json5"),
                          make_player)  # fmt: skip
        with pytest.raises(TaskError, match="cannot start a worker"):
            list(executor.run(unreachable, job.settings.tasks()))


def test_no_cluster_at_the_address_is_a_readable_error(free_port):
    port = free_port()
    options = ExecutorOptions("ray", ray_address=f"127.0.0.1:{port}")
    absent = rf"no Ray cluster answers at 127.0.0.1:{port}"
    with pytest.raises(ExecutorError, match=absent), open_executor(options):
        pass
    malformed = ExecutorOptions("ray", ray_address="nowhere")
    with pytest.raises(ExecutorError, match="HOST:PORT"), open_executor(malformed):
        pass


def test_without_ray_installed_the_error_says_how_to_install_it(monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", None)
    hint = r"pip install 'qgdm-service\[ray\]'"
    with pytest.raises(ExecutorError, match=hint), open_executor(ExecutorOptions("ray")):
        pass


def test_options_refuse_what_cannot_run():
    with pytest.raises(ValueError, match="--workers must be >= 1"):
        ExecutorOptions("ray", workers=0)
    with pytest.raises(ValueError, match="--ray-address needs --executor ray"):
        ExecutorOptions("local", ray_address="auto")


def _store_rows(folder: Path) -> dict[tuple[str, str, int], dict]:
    """The stored rows of ``folder`` by key, wall-clock columns aside (a key stored twice fails)."""
    rows: dict[tuple[str, str, int], dict] = {}
    with (folder / "episodes.csv").open(newline="") as handle:
        for row in csv.DictReader(handle):
            key = (row["scenario"], row["method"], int(row["episode"]))
            assert key not in rows, f"{key} stored twice"
            rows[key] = {k: v for k, v in row.items() if k not in WALL}
    return rows


def test_a_worker_killed_mid_run_leaves_every_episode_stored_once(ray_head, tmp_path):
    job = _job(methods=("qgdm-g", "idm"), episodes=12, seed=70)
    store = ResultsStore(tmp_path)
    killed: list[int] = []

    def kill_an_actor_once_rows_arrive() -> None:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and not killed:
            pids = _actor_pids(ray_head)
            if pids and store.path.exists() and len(store.done()) >= 2:
                os.kill(pids[0], signal.SIGKILL)
                killed.append(len(store.done()))
            time.sleep(0.05)

    killer = threading.Thread(target=kill_an_actor_once_rows_arrive)
    with RayExecutor(ray_head.address) as executor, store.writing({"seed": 70}):
        killer.start()
        run_tasks(store, job, job.settings.tasks(), executor)
    killer.join()
    tasks = job.settings.tasks()
    assert killed and killed[0] < len(tasks), "the kill came after the run"
    assert sorted(_store_rows(tmp_path)) == sorted(map(tuple, tasks))
    stored = {Task(*r.key()): _fields(r) for r in store.records()}
    assert stored == _rows(LocalExecutor(1).run(job, tasks))  # the retried task's row too


def test_bench_and_cosim_store_the_same_rows_on_ray_as_on_the_local_pool(ray_head, tmp_path):
    from qgdm_bench.cli import main as bench
    from qgdm_cosim.cli import main as cosim

    plan = ["run", "--scenario", "roundabout-2p", "--method", "qgdm-g,cg-ms", "--episodes", "3",
            "--seed", "21", "--in-process"]  # fmt: skip
    assert bench([*plan, "--out", str(tmp_path / "b-local")]) == 0
    assert bench([*plan, "--out", str(tmp_path / "b-ray"), "--executor", "ray",
                  "--ray-address", ray_head.address, "--lockstep", "2"]) == 0  # fmt: skip
    local = _store_rows(tmp_path / "b-local")
    assert len(local) == 6 and _store_rows(tmp_path / "b-ray") == local
    runs = ["run", "--network", "merge", "--demand", "low", "--egos", "2", "--warmup", "5",
            "--duration", "40", "--runs", "2", "--seed", "3", "--in-process",
            "--quiet"]  # fmt: skip
    assert cosim([*runs, "--out", str(tmp_path / "c-local")]) == 0
    assert cosim([*runs, "--out", str(tmp_path / "c-ray"), "--executor", "ray",
                  "--ray-address", ray_head.address]) == 0  # fmt: skip
    local = _store_rows(tmp_path / "c-local")
    assert len(local) == 4 and _store_rows(tmp_path / "c-ray") == local
    summaries = [
        sorted(line["task"] for line in map(json.loads, (tmp_path / f / "network.jsonl").open()))
        for f in ("c-local", "c-ray")
    ]
    assert summaries == [[0, 1], [0, 1]]


def test_a_driver_killed_mid_run_resumes_with_nothing_lost_or_doubled(ray_head, tmp_path, capfd):
    from qgdm_bench.cli import main as bench

    out = tmp_path / "run"
    argv = ["run", "--scenario", "merge-2p", "--method", "qgdm-g", "--episodes", "60",
            "--seed", "90", "--in-process", "--executor", "ray", "--ray-address", ray_head.address,
            "--out", str(out)]  # fmt: skip
    driver = subprocess.Popen([str(BIN / "qgdm-bench"), *argv], stdout=subprocess.DEVNULL,
                              stderr=subprocess.DEVNULL)  # fmt: skip
    try:
        deadline = time.monotonic() + 90
        stored = 0
        while time.monotonic() < deadline and driver.poll() is None:
            csv_file = out / "episodes.csv"
            stored = max(len(csv_file.read_bytes().splitlines()) - 1, 0) if csv_file.exists() else 0
            if stored >= 3:
                break
            time.sleep(0.05)
        assert driver.poll() is None and 3 <= stored < 60, f"driver ended first ({stored} rows)"
        driver.send_signal(signal.SIGKILL)
    finally:
        driver.kill()
        driver.wait(timeout=30)
    deadline = time.monotonic() + 60
    while _actor_pids(ray_head) and time.monotonic() < deadline:  # Ray ends a dead driver's actors
        time.sleep(0.2)
    assert not _actor_pids(ray_head), "the killed driver's workers are still running"
    before = len(_store_rows(out))
    capfd.readouterr()
    assert bench(argv) == 0
    err = capfd.readouterr().err
    assert f"{60 - before} episodes to play, {before} already stored" in err
    assert sorted(_store_rows(out)) == [("merge-2p", "qgdm-g", i) for i in range(60)]
