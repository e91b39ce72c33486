"""A learner the continuous kernels do not implement is refused, never run as another rule.

The continuous kernels know Sarsa(λ), SarsaLandmark (given, none, DDCF) and the history window;
QMDP and Sarsa(λ) on the true state need a model, and Q(λ), the landmark memory and shaping need
kernels of their own. Each once ran silently as Sarsa(λ) or λ = 1 Sarsa under its own name.
"""

from __future__ import annotations

import subprocess
import sys

import pytest

from landmark_rl.agents import learn
from landmark_rl.agents.api import CONTINUOUS_ALGORITHMS
from landmark_rl.agents.params import ALGORITHMS, LearningParams
from landmark_rl.errors import LandmarkRLError
from landmark_rl.experiments.spec import parse_spec

REFUSED = [a for a in ALGORITHMS if a not in CONTINUOUS_ALGORITHMS]


def test_every_other_algorithm_is_listed_as_refused() -> None:
    assert {"qmdp", "sarsa_state", "q_lambda", "q_landmark", "sarsa_landmark_memory"} <= set(
        REFUSED
    )


@pytest.mark.parametrize("algorithm", REFUSED)
def test_learn_refuses_an_algorithm_the_continuous_kernels_do_not_implement(algorithm) -> None:
    with pytest.raises(LandmarkRLError) as info:
        learn("gym:CartPole-v1", algorithm, episodes=3, seed=0)
    message = str(info.value)
    assert "\n" not in message and algorithm in message


def test_shaping_is_refused_on_a_continuous_target() -> None:
    with pytest.raises(LandmarkRLError, match="shaping"):
        learn("gym:CartPole-v1", "sarsa_landmark", episodes=3, params=LearningParams(shaping=True))


def test_a_supported_algorithm_still_runs() -> None:
    result = learn("gym:CartPole-v1", "sarsa_landmark_none", episodes=3, seed=0)
    assert len(result.steps) == 3


def test_a_spec_with_a_refused_entry_fails_before_any_run() -> None:
    text = """
name = "g"
root_seed = 1
runs = 2
domains = ["gym:CartPole-v1"]
algorithms = ["sarsa_lambda", "q_lambda"]
[episodes]
"gym:CartPole-v1" = 5
"""
    with pytest.raises(LandmarkRLError, match=r"^g\.toml:6:31: entry 'q_lambda': ") as info:
        parse_spec(text, "g.toml")
    assert "\n" not in str(info.value)


def test_the_cli_says_one_line_and_exits_2() -> None:
    done = subprocess.run(
        [sys.executable, "-m", "landmark_rl", "run", "gym:CartPole-v1", "--algorithm", "qmdp",
         "--episodes", "3", "--no-progress"],
        capture_output=True, text=True, check=False,
    )  # fmt: skip
    assert done.returncode == 2
    assert done.stderr.count("\n") == 1 and done.stderr.startswith("error: ")
