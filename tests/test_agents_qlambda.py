"""Watkins's Q(λ) and Q(λ) with landmarks: compiled kernel ≡ plain reference ≡ textbook."""

from __future__ import annotations

import numpy as np
import pytest

from landmark_rl.agents import LearningParams, learn
from landmark_rl.agents.beyond import BEYOND_ALGORITHMS, _Memory, _run
from landmark_rl.agents.beyond_reference import reference_beyond_run
from landmark_rl.domains import load_domain
from landmark_rl.model import FinitePOMDP, Presentation, sample_row
from landmark_rl.paper import DOMAIN_NAMES

SHORT = LearningParams(max_steps=400, epsilon_schedule="constant", epsilon_start=0.3, alpha=0.1)


def _compare(model, algorithm, mask, seed, episodes=6, phi=None, params=SHORT, q_start=None):
    """Kernel and reference from the same seed; ``q_start`` (a seed) starts Q at random values
    so that every update moves Q even where no reward is met in a short run."""
    config = BEYOND_ALGORITHMS[algorithm]
    memory = _Memory(algorithm, model, params, config.memory)
    memory.add_landmarks(mask)
    if q_start is not None:
        memory.q[:] = np.random.default_rng(q_start).normal(size=memory.q.shape)
    phi = np.zeros(memory.n_slots) if phi is None else phi
    q0 = memory.q.copy()
    eps = params.epsilons(episodes)
    kern = _run(config, params, model, mask, memory, phi, eps, np.random.default_rng(seed),
                params.alpha, False)  # fmt: skip
    ref = reference_beyond_run(
        model, mask, memory.slot_of, phi, q0, eps, np.random.default_rng(seed), config=config,
        params=params,
    )  # fmt: skip
    np.testing.assert_array_equal(kern[0], ref[0])
    assert kern[1].tobytes() == ref[1].tobytes()
    np.testing.assert_array_equal(kern[2], ref[2])
    assert memory.q.tobytes() == ref[3].tobytes()
    return kern, memory.q


@pytest.mark.parametrize("domain", DOMAIN_NAMES)
@pytest.mark.parametrize("algorithm", ["q_lambda", "q_landmark"])
def test_kernel_equals_reference_on_paper_domains(domain, algorithm):
    model = load_domain(domain)
    mask = np.asarray(model.designer_landmark_mask, dtype=bool)
    if algorithm == "q_lambda":
        mask = np.zeros_like(mask)
    kern, q = _compare(model, algorithm, mask, seed=11, q_start=5)
    assert kern[0].sum() > 0
    assert np.any(q != np.random.default_rng(5).normal(size=q.shape))


def test_learn_runs_the_kernel_on_its_stream():
    model = load_domain("four_rooms")
    result = learn(model, "q_landmark", episodes=6, seed=np.random.default_rng(3), params=SHORT)
    kern, q = _compare(model, "q_landmark", model.designer_landmark_mask, seed=3)
    np.testing.assert_array_equal(result.steps, kern[0])
    assert result.q.tobytes() == q.tobytes()


def chain_mdp(seed: int, n: int = 5, n_actions: int = 3) -> FinitePOMDP:
    """A fully observed stochastic MDP: states 0..n-1, the last one absorbing (goal)."""
    rs = np.random.default_rng(seed)
    T = rs.random((n_actions, n, n)) * (rs.random((n_actions, n, n)) < 0.6)
    T[:, :, n - 1] += 0.1
    T[:, n - 1, :] = 0.0
    T[:, n - 1, n - 1] = 1.0
    T /= T.sum(axis=2, keepdims=True)
    Ob = np.broadcast_to(np.eye(n), (n_actions, n, n)).copy()
    R = rs.normal(size=(n_actions, n, n))
    terminal = np.zeros(n, dtype=bool)
    terminal[n - 1] = True
    start = np.full(n, 1.0 / (n - 1))
    start[n - 1] = 0.0
    return FinitePOMDP(T, Ob, R, start, terminal, presentation=Presentation(f"chain{seed}"))


def textbook_watkins(model, alpha, gamma, lam, epsilons, max_steps, rng):
    """Watkins's Q(λ) as Sutton & Barto (1998, Fig. 7.14) print it, with replacing traces:
    dense e and Q over every (s, a); a* = argmax Q(s', ·), a' if it ties for the max."""
    S, A = model.n_states, model.n_actions
    Q = [[0.0] * A for _ in range(S)]
    ka = model.kernel_arrays
    start_ptr = np.array([0, len(ka.start_states)], dtype=np.int64)

    def choose(s, eps):
        if rng.random() < eps:
            return min(int(rng.random() * A), A - 1)
        best = max(Q[s])
        ties = [b for b in range(A) if Q[s][b] == best]
        return (
            ties[0] if len(ties) == 1 else ties[min(int(rng.random() * len(ties)), len(ties) - 1)]
        )

    all_steps = []
    for eps in epsilons:
        e = [[0.0] * A for _ in range(S)]
        s = int(ka.start_states[sample_row(rng, start_ptr, ka.start_cum, 0)])
        sample_row(rng, ka.init_obs_ptr, ka.init_obs_cum, s)  # the observation is the state
        a = choose(s, eps)
        t = 0
        while True:
            k = sample_row(rng, ka.trans_ptr, ka.trans_cum, s * A + a)
            s2 = int(ka.trans_next[k])
            sample_row(rng, ka.obs_ptr, ka.obs_cum, s2 * A + a)
            r = float(ka.trans_reward[k])
            t += 1
            if model.terminal[s2]:
                delta = r - Q[s][a]
            else:
                a2 = choose(s2, eps)
                a_star = a2 if Q[s2][a2] == max(Q[s2]) else int(np.argmax(Q[s2]))
                delta = r + gamma * Q[s2][a_star] - Q[s][a]
            e[s][a] = 1.0
            for x in range(S):
                for b in range(A):
                    if e[x][b] != 0.0:
                        Q[x][b] += alpha * delta * e[x][b]
            if model.terminal[s2] or t >= max_steps:
                break
            for x in range(S):
                for b in range(A):
                    e[x][b] = e[x][b] * gamma * lam if a2 == a_star else 0.0
            s, a = s2, a2
        all_steps.append(t)
    return np.array(all_steps), np.array(Q)


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_q_lambda_without_landmarks_is_textbook_watkins(seed):
    model = chain_mdp(seed)
    params = LearningParams(alpha=0.2, gamma=0.95, lam=0.8, max_steps=200,
                            epsilon_start=0.4, epsilon_end=0.05)  # fmt: skip
    result = learn(model, "q_lambda", episodes=40, seed=np.random.default_rng(seed), params=params)
    steps, q = textbook_watkins(model, 0.2, 0.95, 0.8, params.epsilons(40), 200,
                                np.random.default_rng(seed))  # fmt: skip
    np.testing.assert_array_equal(result.steps, steps)
    np.testing.assert_allclose(result.q, q, rtol=1e-12, atol=1e-14)
