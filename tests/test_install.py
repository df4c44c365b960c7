"""Installed like a user installs it: the built wheel in a fresh virtualenv, run outside the clone.

The wheel is built from a copy of the working tree and installed with ``--no-deps`` into a new
virtualenv. The test environment's third-party packages are made visible to it through a folder
of links named by a ``.pth`` line, without this project's editable install and without the
eclipse-sumo wheel (the ``cosim`` extra needs only libsumo; eclipse-sumo is for rebuilding
networks). Every command runs from an empty folder.
"""

from __future__ import annotations

import csv
import json
import os
import shutil
import signal
import subprocess
import sys
import sysconfig
import time
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import get_args

import pytest
from PIL import Image

from qgdm_bench import SCENARIO_NAMES
from qgdm_networks import DEMAND_LEVELS, NETWORK_NAMES
from qgdm_service.evaluation.report import MARKDOWN_FILE, PLOT_FILE
from qgdm_service.evaluation.store import EPISODES_FILE
from qgdm_service.world.adaptive import TABLE_FILE
from qgdm_service.world.schema import Maneuver

ROOT = Path(__file__).resolve().parents[1]
NOT_SOURCES = shutil.ignore_patterns(
    ".venv", ".git", "build", "dist", "results", "*.egg-info", "__pycache__", ".*_cache",
    ".hypothesis",
)  # fmt: skip
PACKAGES = ("qgdm_service", "qgdm_bench", "qgdm_cosim", "qgdm_networks", "qgdm_examples")
NOT_THIRD_PARTY = ("__editable__", "qgdm_service-", "eclipse_sumo")
"""Name prefixes of test-environment entries the virtualenv must not see (with ``sumo``)."""


@dataclass(frozen=True)
class Installed:
    """The built wheel and the virtualenv it is installed in."""

    wheel: Path
    venv: Path
    workdir: Path
    """An empty folder outside the clone, the commands' working directory."""

    def environment(self) -> dict[str, str]:
        """The environment of a command: this one, in the virtualenv, without the clone's."""
        environment = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "SUMO_HOME")}
        environment["VIRTUAL_ENV"] = str(self.venv)
        return environment

    def run(
        self, command: str, *args: str, stdin: str | None = None, timeout: float = 60
    ) -> subprocess.CompletedProcess[str]:
        """Run one of the installed commands (``qgdm``, ``qgdm-cosim`` ...) in the workdir."""
        return subprocess.run(
            [self.venv / "bin" / command, *args],
            cwd=self.workdir, input=stdin, capture_output=True, text=True, timeout=timeout,
            env=self.environment(), check=False,
        )  # fmt: skip

    def start(self, command: str, *args: str, log: Path) -> subprocess.Popen[str]:
        """Start an installed command in the background, its output into ``log``."""
        with log.open("w") as out:
            return subprocess.Popen(
                [self.venv / "bin" / command, *args], cwd=self.workdir, stdout=out,
                stderr=subprocess.STDOUT, text=True, env=self.environment(),
            )  # fmt: skip


def _run(command: list, timeout: float) -> None:
    """Run a set-up step; fail the test with its output if it fails."""
    result = subprocess.run(command, capture_output=True, text=True, timeout=timeout, check=False)
    assert result.returncode == 0, f"{command}:\n{result.stdout}{result.stderr}"


@pytest.fixture(scope="module")
def installed(tmp_path_factory: pytest.TempPathFactory) -> Installed:
    """Build the wheel, install it into a fresh virtualenv (third-party packages visible)."""
    base = tmp_path_factory.mktemp("install")
    source, wheels, venv, workdir = (base / name for name in ("src", "wheels", "venv", "work"))
    shutil.copytree(ROOT, source, ignore=NOT_SOURCES)
    _run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", wheels, source], 180)
    (wheel,) = wheels.glob("qgdm_service-*.whl")
    _run([sys.executable, "-m", "venv", "--without-pip", venv], 60)
    python = venv / "bin" / "python"
    _run(
        [sys.executable, "-m", "pip", "--python", python, "install", "--no-deps", "-q", wheel], 120
    )
    third_party = base / "third_party"
    third_party.mkdir()
    for entry in Path(sysconfig.get_path("purelib")).iterdir():
        if entry.name != "sumo" and not entry.name.startswith(NOT_THIRD_PARTY):
            (third_party / entry.name).symlink_to(entry)
    # Only after the install: pip must not see (or try to replace) anything of the test's own.
    purelib = subprocess.run(
        [python, "-c", "import sysconfig; print(sysconfig.get_path('purelib'))"],
        capture_output=True, text=True, check=True,
    ).stdout.strip()  # fmt: skip
    (Path(purelib) / "third_party.pth").write_text(f"{third_party}\n")
    workdir.mkdir()
    return Installed(wheel, venv, workdir)


def test_the_wheel_carries_the_networks_the_examples_and_the_license(installed):
    with zipfile.ZipFile(installed.wheel) as wheel:
        names = set(wheel.namelist())
        metadata = wheel.read(next(n for n in names if n.endswith(".dist-info/METADATA")))
    for network in NETWORK_NAMES:
        assert f"qgdm_networks/{network}/{network}.net.xml" in names
        for level in DEMAND_LEVELS:
            assert f"qgdm_networks/{network}/{network}.{level}.rou.xml" in names
            assert f"qgdm_networks/{network}/{network}.{level}.sumocfg" in names
    examples = {f"qgdm_examples/world/{p.name}" for p in (ROOT / "examples" / "world").iterdir()}
    assert examples and examples <= names
    assert any(n.endswith(".dist-info/licenses/LICENSE") for n in names)
    text = metadata.decode()
    assert "License-Expression: Apache-2.0" in text and "License-File: LICENSE" in text
    requirements = [line for line in text.splitlines() if line.startswith("Requires-Dist:")]
    cosim = [line for line in requirements if 'extra == "cosim"' in line]
    assert cosim and not any("eclipse-sumo" in line for line in cosim)  # libsumo is enough
    assert any(line.startswith("Requires-Dist: eclipse-sumo") for line in requirements)
    assert all('extra == "networks"' in line for line in requirements if "eclipse-sumo" in line)


def test_every_package_is_imported_from_the_virtualenv(installed):
    code = "; ".join([f"import {p}" for p in PACKAGES] + [f"print({p}.__file__)" for p in PACKAGES])
    result = installed.run("python", "-c", code)
    assert result.returncode == 0, result.stderr
    files = [Path(line) for line in result.stdout.split()]
    assert len(files) == len(PACKAGES)
    assert all(file.is_relative_to(installed.venv) for file in files), files


def test_libsumo_finds_its_sumo_home_without_the_eclipse_sumo_wheel(installed):
    code = (
        "import importlib.util, os; assert importlib.util.find_spec('sumo') is None; "
        "import libsumo; print(os.environ['SUMO_HOME'])"
    )
    result = installed.run("python", "-c", code)
    assert result.returncode == 0, result.stderr
    assert Path(result.stdout.strip()).name == "sumo_data"  # the sumo-data wheel libsumo pulls


def test_a_packaged_example_goes_through_qgdm_decide(installed):
    listing = installed.run("qgdm", "example")
    assert listing.returncode == 0, listing.stderr
    assert "merge-2p" in listing.stdout.split()
    example = installed.run("qgdm", "example", "merge-2p")
    assert example.returncode == 0, example.stderr
    decided = installed.run("qgdm", "decide", "-", stdin=example.stdout)
    assert decided.returncode == 0, decided.stderr
    decision = json.loads(decided.stdout)
    assert decision["request_id"] == json.loads(example.stdout)["request_id"]
    assert decision["maneuver"] in get_args(Maneuver)


def test_qgdm_a_decides_from_the_table_shipped_in_the_wheel(installed):
    with zipfile.ZipFile(installed.wheel) as wheel:
        assert f"qgdm_service/world/data/{TABLE_FILE.name}" in wheel.namelist()
    example = json.loads(installed.run("qgdm", "example", "roundabout-2p").stdout)
    example["method"] = "qgdm-a"
    decided = installed.run("qgdm", "decide", "-", stdin=json.dumps(example))
    assert decided.returncode == 0, decided.stderr
    assert json.loads(decided.stdout)["method"] == "qgdm-a"


def test_qgdm_cosim_runs_a_packaged_network_and_reports(installed):
    out = installed.workdir / "cosim"
    ran = installed.run(
        "qgdm-cosim", "run", "--network", "merge", "--demand", "low", "--egos", "1",
        "--warmup", "5", "--duration", "10", "--seed", "1", "--in-process", "--quiet",
        "--out", str(out),
    )  # fmt: skip
    assert ran.returncode == 0, ran.stderr
    with (out / EPISODES_FILE).open() as handle:
        (trip,) = list(csv.DictReader(handle))
    assert trip["network"] == "merge" and trip["method"] == "qgdm-g"
    reported = installed.run("qgdm-cosim", "report", str(out))
    assert reported.returncode == 0, reported.stderr
    assert "qgdm-g" in reported.stdout
    assert (out / MARKDOWN_FILE).is_file() and (out / PLOT_FILE).is_file()


def test_qgdm_bench_runs_one_episode_and_reports(installed):
    out = installed.workdir / "bench"
    ran = installed.run(
        "qgdm-bench", "run", "--in-process", "--scenario", "merge-2p", "--method", "qgdm-g",
        "--episodes", "1", "--seed", "1", "--out", str(out),
    )  # fmt: skip
    assert ran.returncode == 0, ran.stderr
    with (out / EPISODES_FILE).open() as handle:
        (episode,) = list(csv.DictReader(handle))
    assert episode["scenario"] == "merge-2p" and episode["method"] == "qgdm-g"
    reported = installed.run("qgdm-bench", "report", str(out))
    assert reported.returncode == 0, reported.stderr
    assert "merge-2p" in reported.stdout
    assert (out / MARKDOWN_FILE).is_file() and (out / PLOT_FILE).is_file()
    replayed = installed.run(
        "qgdm-bench", "replay", str(out), "--scenario", "merge-2p", "--method", "qgdm-g",
        "--episode", "0", "--out", "ep.gif",
    )  # fmt: skip
    assert replayed.returncode == 0, replayed.stderr
    assert "same outcome as stored" in replayed.stdout
    with Image.open(installed.workdir / "ep.gif") as gif:
        assert gif.n_frames > 1


def test_qgdm_serve_answers_qgdm_query_through_a_zenoh_config_file(installed, free_port):
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    log = installed.workdir / "serve.log"
    server = installed.start(
        "qgdm", "serve", "--listen", endpoint, "--replica-id", "wheel", log=log
    )
    try:
        deadline = time.monotonic() + 30
        status = installed.run("qgdm", "status", "--connect", endpoint, "--timeout", "1")
        while status.returncode != 0 and time.monotonic() < deadline and server.poll() is None:
            status = installed.run("qgdm", "status", "--connect", endpoint, "--timeout", "1")
        assert status.returncode == 0, f"{status.stderr}\nqgdm serve: {log.read_text()}"
        assert [replica["replica"] for replica in json.loads(status.stdout)] == ["wheel"]
        config = installed.workdir / "client.json5"
        config.write_text(
            f'{{mode: "peer", connect: {{endpoints: ["{endpoint}"]}},'
            " scouting: {multicast: {enabled: false}}}\n"
        )
        example = installed.run("qgdm", "example", "roundabout-3p").stdout
        asked = installed.run("qgdm", "query", "--zenoh-config", str(config), "-", stdin=example)
        assert asked.returncode == 0, asked.stderr
        decision = json.loads(asked.stdout)
        assert decision["request_id"] == json.loads(example)["request_id"]
        assert decision["maneuver"] in get_args(Maneuver) and not decision["fallback"]
    finally:
        server.send_signal(signal.SIGINT)  # drains and exits 0
        try:
            code = server.wait(timeout=15)
        finally:
            server.kill()
            server.wait()
    assert code == 0, log.read_text()


def test_every_gymnasium_environment_is_made_from_the_wheel(installed):
    made = installed.run(
        "python", "-c",
        "import gymnasium, qgdm_bench\n"
        "for gym_id in qgdm_bench.GYM_IDS:\n"
        "    gymnasium.make(gym_id).reset(seed=0)\n"
        "    print(gym_id)\n"
        "print(qgdm_bench.__file__)",
    )  # fmt: skip
    assert made.returncode == 0, made.stderr
    *ids, module = made.stdout.split()
    assert ids == [f"qgdm/{name}-v0" for name in SCENARIO_NAMES]
    assert Path(module).is_relative_to(installed.venv)
    # The module:id form imports qgdm_bench itself.
    code = (
        "import gymnasium; env = gymnasium.make('qgdm_bench:qgdm/merge-2p-v0'); env.reset(seed=0)"
    )
    stepped = installed.run("python", "-c", f"{code}; print(env.step(0)[4]['maneuver'])")
    assert stepped.returncode == 0, stepped.stderr
    assert stepped.stdout.strip() in get_args(Maneuver)


def test_rebuilding_the_networks_without_eclipse_sumo_says_what_to_install(installed):
    result = installed.run("python", "-m", "qgdm_networks.build", "--out", "rebuilt")
    assert result.returncode == 1
    assert "pip install 'qgdm-service[networks]'" in result.stderr
    assert "Traceback" not in result.stderr
