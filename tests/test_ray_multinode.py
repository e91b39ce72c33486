"""A real two-node Ray cluster on this machine: a sweep through ``--address`` ≡ the local backend.

``ray start --head`` and a second node (``ray start --address``) run as ``--block`` child
processes, each in its own session (process group) with its own temporary directory and ports
chosen free; the CLI runs a small sweep on the cluster (``reproduce --backend ray --address``)
and the stored data must equal, byte for byte, the same spec run with the local backend. Both
nodes are stopped by their own process ids (never ``ray stop``, which would stop every Ray on the
machine), also when the test fails. Skipped only when ray is not installed.
"""

from __future__ import annotations

import os
import random
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest

import landmark_rl
from landmark_rl.experiments.runner import run_sweep
from landmark_rl.experiments.spec import parse_spec
from landmark_rl.experiments.store import RunStore

pytest.importorskip("ray")

SPEC = """
name = "multinode"
root_seed = 23
runs = 3
domains = ["four_rooms"]
algorithms = ["sarsa_lambda", "sarsa_landmark", "sarsa_landmark_ddcf"]
[episodes]
four_rooms = 30
[discovery]
episodes = 10
"""
#: Seconds to wait for a node to come up, for the sweep, and for a node to stop.
START_TIMEOUT = 40
SWEEP_TIMEOUT = 90
STOP_TIMEOUT = 15
#: Ports each node binds besides the GCS port of the head and the worker ports.
NODE_PORTS = (
    "--node-manager-port",
    "--object-manager-port",
    "--metrics-export-port",
    "--dashboard-agent-listen-port",
    "--dashboard-agent-grpc-port",
    "--runtime-env-agent-port",
)
N_WORKER_PORTS = 20


def _free_ports(n: int) -> list[int]:
    """n distinct ports that are free now (bound to port 0, then released)."""
    sockets = []
    try:
        for _ in range(n):
            s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
            s.bind(("127.0.0.1", 0))
            sockets.append(s)
        return [s.getsockname()[1] for s in sockets]
    finally:
        for s in sockets:
            s.close()


def _free_port_range(n: int) -> int:
    """The first of n consecutive free ports (probed in a random high range)."""
    rs = random.Random(os.getpid() ^ time.time_ns())
    for _ in range(200):
        first = rs.randrange(20_000, 60_000 - n)
        try:
            sockets = []
            for port in range(first, first + n):
                s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
                sockets.append(s)
                s.bind(("127.0.0.1", port))
            return first
        except OSError:
            continue
        finally:
            for s in sockets:
                s.close()
    raise RuntimeError("no free port range found")


class Node:
    """One ``ray start --block`` process in its own session and temporary directory."""

    def __init__(self, args: list[str], temp_dir: Path, env: dict[str, str]) -> None:
        self.temp_dir = temp_dir
        self.log = open(temp_dir / "ray-start.log", "w")  # closed in stop()
        self.process = subprocess.Popen(
            [sys.executable, "-m", "ray.scripts.scripts", "start", "--block", *args],
            stdout=self.log,
            stderr=subprocess.STDOUT,
            env=env,
            start_new_session=True,
        )

    def wait_ready(self) -> None:
        """Until the node wrote its cluster address file (just before it blocks)."""
        address_file = self.temp_dir / "ray_current_cluster"
        deadline = time.monotonic() + START_TIMEOUT
        while not address_file.exists():
            if self.process.poll() is not None:
                code = self.process.returncode
                raise AssertionError(f"ray start exited ({code}):\n{self.tail()}")
            if time.monotonic() > deadline:
                raise AssertionError(f"ray start not ready in {START_TIMEOUT} s:\n{self.tail()}")
            time.sleep(0.2)

    def tail(self) -> str:
        self.log.flush()
        return "\n".join((self.temp_dir / "ray-start.log").read_text().splitlines()[-15:])

    def stop(self) -> None:
        """SIGTERM to ``ray start --block`` (it shuts its node down), then SIGKILL its group."""
        if self.process.poll() is None:
            self.process.terminate()
            try:
                self.process.wait(timeout=STOP_TIMEOUT)
            except subprocess.TimeoutExpired:
                pass
        try:
            os.killpg(self.process.pid, signal.SIGKILL)  # leftovers of this node's session only
        except ProcessLookupError:
            pass
        self.process.wait(timeout=STOP_TIMEOUT)
        self.log.close()


def _node_args(temp_dir: Path) -> list[str]:
    ports = _free_ports(len(NODE_PORTS))
    first = _free_port_range(N_WORKER_PORTS)
    args = ["--num-cpus=1", f"--temp-dir={temp_dir}", "--disable-usage-stats"]
    args += [f"{flag}={port}" for flag, port in zip(NODE_PORTS, ports, strict=True)]
    args += [f"--min-worker-port={first}", f"--max-worker-port={first + N_WORKER_PORTS - 1}"]
    return args


def _wait_for_port(port: int, node: Node) -> None:
    """Until the head's GCS accepts connections (the second node needs it to start)."""
    deadline = time.monotonic() + START_TIMEOUT
    while True:
        with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
            if s.connect_ex(("127.0.0.1", port)) == 0:
                return
        if node.process.poll() is not None or time.monotonic() > deadline:
            raise AssertionError(f"the head's GCS port {port} did not open:\n{node.tail()}")
        time.sleep(0.2)


def _assert_two_nodes(address: str) -> None:
    """The cluster at ``address`` has two live nodes with one CPU each."""
    import ray

    assert not ray.is_initialized()
    ray.init(address=address, log_to_driver=False)
    try:
        alive = [n for n in ray.nodes() if n["Alive"]]
        assert [n["Resources"].get("CPU") for n in alive] == [1.0, 1.0], alive
    finally:
        ray.shutdown()


def _stored(results_dir: Path, spec) -> dict:
    store = RunStore(results_dir, spec)
    return {a: store.read(a).data for a in store.addresses() if store.path(a).exists()}


def test_a_sweep_on_a_two_node_cluster_equals_the_local_backend(tmp_path):
    spec_file = tmp_path / "multinode.toml"
    spec_file.write_text(SPEC)
    spec = parse_spec(SPEC, source=str(spec_file))
    # Short paths: Ray's unix sockets live under the temporary directory (≤ 107 bytes).
    root = Path(tempfile.mkdtemp(prefix="lrt", dir="/tmp"))
    src = str(Path(landmark_rl.__file__).resolve().parents[1])
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join([src, os.environ.get("PYTHONPATH", "")]),
        "RAY_USAGE_STATS_ENABLED": "0",
        "OMP_NUM_THREADS": "1",
    }
    nodes: list[Node] = []
    try:
        head_dir, second_dir = root / "h", root / "w"
        head_dir.mkdir()
        second_dir.mkdir()
        # The head runs a minimal dashboard even with --include-dashboard=false (default port
        # 8265, no retries): give it a free port too.
        gcs_port, dashboard_port = _free_ports(2)
        head_args = ["--head", "--include-dashboard=false", f"--port={gcs_port}"]
        head_args += [f"--dashboard-port={dashboard_port}", "--node-ip-address=127.0.0.1"]
        nodes.append(Node(head_args + _node_args(head_dir), head_dir, env))
        _wait_for_port(gcs_port, nodes[0])
        address = f"127.0.0.1:{gcs_port}"
        second_args = [f"--address={address}", "--node-ip-address=127.0.0.1"]
        nodes.append(Node(second_args + _node_args(second_dir), second_dir, env))
        # The reference while the nodes start: the same spec on the local backend.
        local_out = tmp_path / "local"
        outcome = run_sweep(spec, local_out, backend="local", workers=1, progress=False)
        assert outcome.complete
        for node in nodes:
            node.wait_ready()

        cluster_out = tmp_path / "cluster"
        command = [sys.executable, "-m", "landmark_rl", "reproduce", "--spec", str(spec_file)]
        command += ["--out", str(cluster_out), "--backend", "ray", "--address", address]
        command += ["--workers", "2", "--runs-per-task", "1", "--no-report", "--no-progress"]
        _assert_two_nodes(address)
        run = subprocess.run(
            command, capture_output=True, text=True, env=env, timeout=SWEEP_TIMEOUT
        )
        assert run.returncode == 0, run.stderr[-3000:]

        got = _stored(cluster_out, spec)
        expected = _stored(local_out, spec)
        assert set(got) == set(expected) and len(expected) == spec.total_runs
        for address_key, data in expected.items():
            assert set(got[address_key]) == set(data), address_key
            for key, array in data.items():
                other = got[address_key][key]
                assert other.dtype == array.dtype and other.shape == array.shape, key
                assert other.tobytes() == array.tobytes(), (address_key, key)
    finally:
        for node in reversed(nodes):
            node.stop()
        shutil.rmtree(root, ignore_errors=True)
    for node in nodes:
        assert node.process.returncode is not None
