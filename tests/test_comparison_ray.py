"""``python -m training.comparison --address``: the batches as Ray tasks on a running cluster give the
local pool's episodes, on a head started here on loopback and ended with every process it started.

Marked ``ray``: they need Ray (the ``ray`` extra) and run in its own environment (``make test-ray``).
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import pytest

from training.comparison.compare import main

pytestmark = [pytest.mark.ray, pytest.mark.integration]

ROOT = Path(__file__).resolve().parent.parent
TINY = ["--quick", "--tasks", "reach", "--noise", "0", "--policies", "pcs", "greedy", "--families", "paper", "random"]
START_SECONDS = 120.0  # for the head to write its address
STOP_SECONDS = 30.0  # for the head's processes to end after SIGTERM


@dataclass(frozen=True)
class Head:
    """A running head node: its address and the environment its drivers need."""

    address: str
    env: dict[str, str]
    group: int  # the process group of the head and every process it started


def _free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return int(probe.getsockname()[1])


def _group_members(group: int) -> list[int]:
    """The live (not zombie) processes of process group ``group``."""
    members = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue  # ended meanwhile
        if int(fields[2]) == group and fields[0] != "Z":
            members.append(int(stat.parent.name))
    return members


def _mentioning(text: str) -> list[int]:
    """The processes whose command line contains ``text``."""
    found = []
    for cmdline in Path("/proc").glob("[0-9]*/cmdline"):
        try:
            if text.encode() in cmdline.read_bytes():
                found.append(int(cmdline.parent.name))
        except OSError:
            continue
    return found


@pytest.fixture
def ray_head() -> Iterator[Head]:
    """``ray start --head --block`` on loopback with 2 CPUs, in its own session and temp folder; ended by
    SIGTERM (not SIGINT, which a background script's children ignore), then SIGKILL to its process group
    if anything is left; the test fails if a process of it outlives that."""
    pytest.importorskip("ray")  # the marker keeps this file out of environments without Ray
    temp = Path(tempfile.mkdtemp(prefix="ray-", dir="/tmp"))  # short: Ray's socket paths must fit 107 bytes
    env = {
        **os.environ,
        # Linux Ray binds the machine's outward address even for --node-ip-address=127.0.0.1; this
        # keeps the head, its workers and the drivers on loopback.
        "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER": "0",
        # The workers import this checkout, as the driver does.
        "PYTHONPATH": os.pathsep.join([str(ROOT), *filter(None, [os.environ.get("PYTHONPATH")])]),
    }
    command = [
        str(Path(sys.executable).with_name("ray")), "start", "--head", "--block", "--port=0",
        "--node-ip-address=127.0.0.1", "--num-cpus=2", "--include-dashboard=false", "--disable-usage-stats",
        f"--dashboard-port={_free_port()}", f"--ray-client-server-port={_free_port()}", f"--temp-dir={temp}",
    ]  # fmt: skip
    log = (temp / "head.log").open("w")
    head = subprocess.Popen(command, env=env, stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
    try:
        address_file = temp / "ray_current_cluster"
        deadline = time.monotonic() + START_SECONDS
        while not address_file.exists() or not address_file.read_text().strip():
            assert head.poll() is None, (temp / "head.log").read_text()[-3000:]
            assert time.monotonic() < deadline, "the head wrote no address"
            time.sleep(0.5)
        address = address_file.read_text().strip()
        assert address.startswith("127.0.0.1:"), address
        yield Head(address, env, head.pid)
    finally:
        head.send_signal(signal.SIGTERM)  # ray start --block ends what it started
        try:
            head.wait(timeout=STOP_SECONDS)
        except subprocess.TimeoutExpired:
            head.kill()
            head.wait()
        deadline = time.monotonic() + STOP_SECONDS
        while _group_members(head.pid) and time.monotonic() < deadline:
            time.sleep(0.5)
        left = _group_members(head.pid)
        if left:
            os.killpg(head.pid, signal.SIGKILL)
        log.close()
        stray = [pid for pid in _mentioning(str(temp)) if pid != os.getpid()]
        shutil.rmtree(temp, ignore_errors=True)
        assert not left, f"processes of the head outlived its SIGTERM by {STOP_SECONDS} s: {left}"
        assert not stray, f"processes of the head's session are still running: {stray}"


def test_the_batches_on_a_ray_cluster_give_the_pools_episodes(ray_head: Head, tmp_path: Path) -> None:
    command = [sys.executable, "-m", "training.comparison", *TINY, "--address", ray_head.address]
    driver = subprocess.run(
        [*command, "--out", str(tmp_path / "ray")],
        env=ray_head.env, cwd=tmp_path, capture_output=True, text=True, timeout=600, check=False,
    )  # fmt: skip
    assert driver.returncode == 0, driver.stderr[-3000:]
    assert f"on the Ray cluster at {ray_head.address} (2 CPUs)" in driver.stdout
    main([*TINY, "--jobs", "2", "--out", str(tmp_path / "pool")])
    for name in ("episodes.json", "cases.json", "summary.json", "aggregate.json"):
        assert (tmp_path / "ray" / name).read_bytes() == (tmp_path / "pool" / name).read_bytes(), name
    episodes = json.loads((tmp_path / "ray" / "episodes.json").read_text(encoding="utf-8"))
    assert len(episodes) == 2 * 2 * 3  # policies x families x cases


def test_an_address_where_nothing_answers_is_refused_at_once() -> None:
    from actuator_env.errors import ConfigError

    pytest.importorskip("ray")
    port = _free_port()  # closed again: nothing listens there
    started = time.monotonic()
    with pytest.raises(ConfigError, match=rf"--address 127.0.0.1:{port}: nothing answers there"):
        main([*TINY, "--address", f"127.0.0.1:{port}"])
    assert time.monotonic() - started < 60  # Ray's own retries would take minutes
