"""`pip install .` into a fresh venv, then the installed command works outside the repository.

The venv gets the package itself by a real ``pip install --no-deps .`` (a wheel built from
pyproject.toml in pip's isolated build environment, so the build backend comes from the package
index), and its dependencies (numpy, numba, gymnasium, ...) from the running interpreter's
site-packages through a ``.pth`` file, so that the test needs no download of them. It checks what
installing can break: the build, the ``landmark-rl`` entry point, the shipped package data (the
domain maps, the experiment specs, ``py.typed``) and the version metadata.
"""

from __future__ import annotations

import os
import subprocess
import sys
import venv
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _dependency_paths() -> list[str]:
    return [p for p in sys.path if p.endswith(("site-packages", "dist-packages"))]


@pytest.mark.slow
def test_pip_install_then_version_and_run_outside_the_repository(tmp_path):
    env_dir = tmp_path / "venv"
    venv.EnvBuilder(with_pip=True).create(env_dir)
    python = env_dir / "bin" / "python"
    purelib = subprocess.run(
        [python, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
        capture_output=True, text=True, check=True,
    ).stdout.strip()  # fmt: skip
    # After the venv's own site-packages: the installed landmark_rl wins over any other copy.
    (Path(purelib) / "_landmark_rl_test_deps.pth").write_text(
        "\n".join(_dependency_paths()) + "\n", encoding="utf-8"
    )
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    install = subprocess.run(
        [python, "-m", "pip", "install", "--quiet", "--no-deps", str(ROOT)],
        capture_output=True, text=True, env=env, timeout=900,
    )  # fmt: skip
    assert install.returncode == 0, install.stderr[-3000:]
    outside = tmp_path / "elsewhere"
    outside.mkdir()
    command = env_dir / "bin" / "landmark-rl"

    def run(*args):
        done = subprocess.run(
            [str(command), *args], cwd=outside, capture_output=True, text=True, env=env
        )
        assert done.returncode == 0, done.stderr[-3000:]
        return done

    assert run("--version").stdout.strip() == "landmark-rl 0.1.0"
    summary = run("run", "four_rooms", "--episodes", "50", "--json").stdout
    assert '"domain": "four_rooms"' in summary and '"episodes": 50' in summary
    where = subprocess.run(
        [python, "-c", "import landmark_rl, pathlib; print(pathlib.Path(landmark_rl.__file__))"],
        cwd=outside, capture_output=True, text=True, env=env, check=True,
    ).stdout.strip()  # fmt: skip
    assert Path(where).is_relative_to(env_dir), where  # the installed copy, not the sources
    package = Path(where).parent
    assert (package / "py.typed").exists()
    assert sorted(p.name for p in (package / "domains" / "maps").glob("*.map"))
