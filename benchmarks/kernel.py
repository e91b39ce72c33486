"""Measurements for ``benchmarks/run.py``: kernel speed, baselines, compile and start-up time.

All numbers are per core: every measurement runs in one process, one at a time.
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
#: mushroom-rl's own venv, made on first use and kept between runs: under the temporary directory
#: (or ``LANDMARK_RL_BENCH_DIR``), never in the checkout.
MUSHROOM_VENV = (
    Path(os.environ.get("LANDMARK_RL_BENCH_DIR") or tempfile.gettempdir())
    / "landmark-rl-venv-mushroom"
)
MUSHROOM_DRIVER = HERE / "kernel_mushroom_driver.py"
sys.path.insert(0, str(HERE))


def kernel_speed(domain: str, algorithm: str, repeats: int = 3) -> dict:
    """Steps per CPU second of ``learn()`` over a full run with the paper's parameters.

    The median over ``repeats`` seeds; compilation is excluded (``learning_cpu_seconds``).
    """
    from landmark_rl.agents import learn
    from landmark_rl.domains import load_domain

    model = load_domain(domain)
    learn(model, algorithm, episodes=1, seed=0)  # compile / load the cache first
    rates, mean_steps = [], []
    for seed in range(repeats):
        result = learn(model, algorithm, seed=seed)
        rates.append(result.steps.sum() / result.learning_cpu_seconds)
        mean_steps.append(result.steps.mean())
    return {
        "steps_per_second": statistics.median(rates),
        "episodes": int(result.episodes),
        "mean_steps": float(np.mean(mean_steps)),
    }


def _floor_call(model, rule, params, q, mask, epsilons, rng):
    """:func:`kernel_floor.floor_kernel` with :func:`run_episodes`' arguments (q fixed)."""
    from kernel_floor import floor_kernel

    empty = np.empty(0, dtype=np.int64)
    return floor_kernel(
        rng, model.kernel_arrays, np.ascontiguousarray(mask, dtype=np.bool_), q.reshape(-1),
        np.ascontiguousarray(epsilons, dtype=np.float64), int(rule), params.alpha,
        params.gamma, params.lam, params.max_steps, params.trace_cutoff, empty, empty,
    )[0]  # fmt: skip


def _rate(steps, seconds):
    return float(np.sum(steps)) / max(seconds, 1e-9)


def kernels_vs_floor(domain: str, algorithm: str, repeats: int = 3) -> dict:
    """Every exact kernel, the chosen one, the roofline, the floor and the pure simulation.

    Full runs with the paper's parameters. Per seed 0..repeats-1, in turn (so that load from
    other processes hits every measurement of a seed alike): each kernel in :data:`KERNELS` from
    Q = 0; the inlined no-learning floor on the final Q of that seed's run with the same ε
    schedule; the pure simulation (the floor with ε = 1); the counting twin of the reference
    (changed Q additions per step). Steps per CPU second of the kernel call alone, medians over
    the seeds; the roofline per seed is ``1 / (1/floor + changed per step × addition cost)``
    (:mod:`roofline`). Every kernel's step counts and Q bits are checked equal (they are exact)
    before a number is reported.
    """
    from roofline import addition_cost_ns, counting_run, roofline_steps_per_second

    from landmark_rl.agents import LearningParams
    from landmark_rl.agents.kernels import KERNELS, chosen_kernel, run_with_params
    from landmark_rl.agents.params import rule_of
    from landmark_rl.domains import DEFAULT_EPISODES, load_domain

    model = load_domain(domain)
    rule = rule_of(algorithm)
    mask = model.designer_landmark_mask
    params = LearningParams()
    epsilons = params.epsilons(DEFAULT_EPISODES.get(domain, 2000))
    ones = np.ones_like(epsilons)
    shape = (model.n_observations, model.n_actions)
    chosen = chosen_kernel(rule, params.gamma, params.lam)  # what run_episodes runs unnamed
    for name in KERNELS:  # compile or load every kernel first
        run_with_params(model, rule, params, np.zeros(shape), mask, epsilons[:1],
                        np.random.default_rng(), kernel=name)  # fmt: skip
    _floor_call(model, rule, params, np.zeros(shape), mask, epsilons[:1], np.random.default_rng())
    counting_run(model, rule, params, mask, epsilons[:1], 0)
    add_ns = addition_cost_ns()
    rates: dict[str, list[float]] = {name: [] for name in (*KERNELS, "floor", "pure", "roofline")}
    mean_steps, changed_per_step = [], []
    for seed in range(repeats):
        results = {}
        for name in KERNELS:
            q = np.zeros(shape)
            t0 = time.process_time()
            batch = run_with_params(
                model, rule, params, q, mask, epsilons, np.random.default_rng(seed), kernel=name
            )
            rates[name].append(_rate(batch.steps, time.process_time() - t0))
            results[name] = (batch.steps, q)
        steps, q = results[chosen]
        for name, (other_steps, other_q) in results.items():
            if not (np.array_equal(other_steps, steps) and
                    np.array_equal(other_q.view(np.int64), q.view(np.int64))):  # fmt: skip
                raise AssertionError(f"{name} differs from {chosen} on {domain} {algorithm}")
        mean_steps.append(steps.mean())
        t0 = time.process_time()
        floor_steps = _floor_call(
            model, rule, params, q.copy(), mask, epsilons, np.random.default_rng(seed)
        )
        rates["floor"].append(_rate(floor_steps, time.process_time() - t0))
        t0 = time.process_time()
        pure_steps = _floor_call(
            model, rule, params, q.copy(), mask, ones, np.random.default_rng(seed)
        )
        rates["pure"].append(_rate(pure_steps, time.process_time() - t0))
        count_steps, _, changed, count_q = counting_run(model, rule, params, mask, epsilons, seed)
        if not np.array_equal(count_q.view(np.int64), q.view(np.int64)):
            raise AssertionError(f"the counting twin differs on {domain} {algorithm}")
        changed_per_step.append(changed / count_steps.sum())
        rates["roofline"].append(
            roofline_steps_per_second(rates["floor"][-1], changed_per_step[-1], add_ns)
        )
    med = {name: statistics.median(values) for name, values in rates.items()}
    # Ratios per seed, then the median: each seed's numbers were taken side by side.
    per_seed = {
        "vs_roofline": [k / r for k, r in zip(rates[chosen], rates["roofline"], strict=True)],
        "vs_floor": [k / f for k, f in zip(rates[chosen], rates["floor"], strict=True)],
    }
    return {
        "chosen_kernel": chosen,
        **{f"kernel_{name}": med[name] for name in KERNELS},
        "chosen": med[chosen],
        "roofline": med["roofline"],
        "floor": med["floor"],
        "pure": med["pure"],
        "chosen_vs_roofline": statistics.median(per_seed["vs_roofline"]),
        "chosen_vs_floor": statistics.median(per_seed["vs_floor"]),
        "changed_additions_per_step": statistics.median(changed_per_step),
        "addition_ns": add_ns,
        "mean_steps": float(np.mean(mean_steps)),
        "repeats": repeats,
    }


def numpy_speed(domain: str, algorithm: str, n_steps: int = 20_000) -> dict:
    """Steps per CPU second of the plain Python + numpy implementation (first n_steps steps)."""
    from kernel_numpy_baseline import numpy_sarsa

    from landmark_rl.agents import LearningParams
    from landmark_rl.domains import DEFAULT_EPISODES, load_domain

    model = load_domain(domain)
    steps, cpu = numpy_sarsa(
        model, algorithm, LearningParams(), n_steps, DEFAULT_EPISODES.get(domain, 2000)
    )
    return {"steps_per_second": steps / cpu}


def ensure_mushroom_venv() -> tuple[bool, str]:
    """Create :data:`MUSHROOM_VENV` with mushroom-rl if missing; (ok, why not)."""
    python = MUSHROOM_VENV / "bin" / "python"
    check = [str(python), "-c", "import mushroom_rl.algorithms.value, mushroom_rl.core"]
    if python.exists() and subprocess.run(check, capture_output=True).returncode == 0:
        return True, ""
    print(f"creating {MUSHROOM_VENV} (pip install mushroom-rl) ...", file=sys.stderr)
    made = subprocess.run([sys.executable, "-m", "venv", str(MUSHROOM_VENV)], capture_output=True)
    if made.returncode != 0:
        return False, "venv creation failed: " + made.stderr.decode()[-300:]
    pip = subprocess.run(
        [str(python), "-m", "pip", "install", "-q", "mushroom-rl"], capture_output=True
    )
    if pip.returncode != 0:
        last = [line for line in pip.stderr.decode().splitlines() if line.strip()][-1:]
        return False, "pip install mushroom-rl failed: " + " ".join(last)[:300]
    probe = subprocess.run(check, capture_output=True)
    if probe.returncode != 0:
        last = [line for line in probe.stderr.decode().splitlines() if line.strip()][-1:]
        return False, "mushroom-rl does not import: " + " ".join(last)[:300]
    return True, ""


def mushroom_speed(domain: str, n_steps: int = 20_000) -> dict:
    """Steps per CPU second of mushroom-rl's tabular SARSALambda, in its own venv."""
    from landmark_rl.agents import LearningParams
    from landmark_rl.domains import load_domain

    ok, why = ensure_mushroom_venv()
    if not ok:
        return {"steps_per_second": None, "why": why}
    model = load_domain(domain)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / f"{domain}.npz"
        np.savez(
            path,
            transitions=model.transitions,
            observations=model.observations,
            rewards=model.rewards,
            start=model.start,
            terminal=model.terminal,
            gamma=LearningParams().gamma,
            max_steps=LearningParams().max_steps,
        )
        run = subprocess.run(
            [str(MUSHROOM_VENV / "bin" / "python"), str(MUSHROOM_DRIVER), str(path), str(n_steps)],
            capture_output=True,
            text=True,
        )
    if run.returncode != 0:
        last = [line for line in run.stderr.splitlines() if line.strip()][-1:]
        return {"steps_per_second": None, "why": "driver failed: " + " ".join(last)[:300]}
    data = json.loads(run.stdout.strip().splitlines()[-1])
    return {"steps_per_second": data["steps"] / data["cpu_seconds"]}


_STARTUP = """
import time
t0 = time.perf_counter()
from landmark_rl.agents import learn
from landmark_rl.domains import load_domain
t1 = time.perf_counter()
model = load_domain("four_rooms")
t2 = time.perf_counter()
learn(model, "sarsa_landmark", episodes=1)
t3 = time.perf_counter()
print(t1 - t0, t2 - t1, t3 - t2)
"""


def startup_times() -> dict:
    """Import, model build and first ``learn()`` call, with a fresh and with a warm numba cache.

    ``first_learn`` is the kernel's compile time (cold) or cache-load time (cached); ``process``
    is the wall time of the whole ``python -c`` process.
    """
    out = {}
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache}
        for label in ("cold", "cached"):
            start = time.perf_counter()
            run = subprocess.run(
                [sys.executable, "-c", _STARTUP], capture_output=True, text=True, env=env
            )
            elapsed = time.perf_counter() - start
            if run.returncode != 0:
                raise RuntimeError(run.stderr)
            imports, model, first = (float(x) for x in run.stdout.split())
            out[label] = {"imports": imports, "model": model, "first_learn": first}
            out[label]["process"] = elapsed
    return out
