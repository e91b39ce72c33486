"""The README's "Continuous spaces" paragraph states the committed continuous report's numbers."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
REPORT = ROOT / "docs" / "results" / "continuous" / "report.json"

ACROBOT = "gym_Acrobot-v1+bins_3"
ACROBOT_HIDDEN = "gym_Acrobot-v1+observe_0_1_2_3+bins_5"
CARTPOLE = "gym_CartPole-v1"
ORDER = (
    "sarsa_lambda",
    "sarsa_landmark_none",
    "sarsa_landmark_ddcf",
    "sarsa_landmark_ddcf_improved",
)


def section() -> str:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    body = text.split("## Continuous spaces\n", 1)[1].split("\n## ", 1)[0]
    return " ".join(body.split())


def test_section_follows_minigrid_layouts():
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    headings = re.findall(r"^## (.+)$", text, flags=re.M)
    assert headings[headings.index("MiniGrid layouts") + 1] == "Continuous spaces"


def test_readme_numbers_are_the_reports():
    report = json.loads(REPORT.read_text(encoding="utf-8"))
    domains = report["domains"]
    text = section()

    def rate(domain, algorithm):
        return f"{domains[domain]['algorithms'][algorithm]['last100_success_rate']['mean']:.2f}"

    def marks(domain, algorithm):
        return f"{domains[domain]['algorithms'][algorithm]['landmarks_per_run']['mean']:.1f}"

    full = [rate(ACROBOT, a) for a in ORDER]
    assert (
        f"rate of {full[0]} with Sarsa(λ), {full[1]} with the no-landmark ablation, {full[2]} with "
        f"DDCF (paper preset, {marks(ACROBOT, ORDER[2])} landmarks per run) and {full[3]} with the "
        f"improved preset ({marks(ACROBOT, ORDER[3])} landmarks per run)"
    ) in text
    hidden = [rate(ACROBOT_HIDDEN, a) for a in ORDER]
    assert f"hidden, {hidden[0]}, {hidden[1]}, {hidden[2]} and {hidden[3]};" in text
    window = [rate(domain, "sarsa_window") for domain in (ACROBOT, ACROBOT_HIDDEN)]
    assert (
        f"the memory baseline `sarsa_window` (the last 2 bins and the action between) reaches "
        f"{window[0]}, hidden {window[1]}."
    ) in text
    cart = domains[CARTPOLE]["algorithms"]
    assert (
        f"last-100 mean steps {cart['sarsa_lambda']['last100_mean_steps']['mean']:.1f} for "
        f"Sarsa(λ) and {cart['sarsa_landmark_ddcf']['last100_mean_steps']['mean']:.1f} for DDCF"
    ) in text
    car = max(
        row["last100_success_rate"]["mean"]
        for name, entry in domains.items()
        if name.startswith("gym_MountainCar")
        for row in entry["algorithms"].values()
    )
    assert f"at most {car:.2f} of the last episodes" in text
    # "DDCF identifies nothing" on CartPole and MountainCar, for the reason stated.
    for name, entry in domains.items():
        if name.startswith(("gym_CartPole", "gym_MountainCar")):
            for algorithm, row in entry["algorithms"].items():
                if "ddcf" in algorithm:
                    assert row["identified_bins"] == []
                    assert row["successful_discovery_episodes"] == 0
                    assert f"none of its {row['discovery_episodes']} discovery episodes" in text
    assert report["runs"] == 20 and "20 runs per cell" in text


def test_committed_report_is_of_the_current_spec():
    """The spec hash covers what is ours (the spec, the discretisations, the compiled dynamics'
    identity and time limits), not the Gymnasium release: every domain of the spec is compiled."""
    from landmark_rl.experiments.spec import load_spec

    report = json.loads(REPORT.read_text(encoding="utf-8"))
    assert all(entry["compiled"] for entry in report["domains"].values())
    assert load_spec(ROOT / "experiments" / "continuous.toml").spec_hash == report["spec_hash"]


def test_committed_report_was_made_with_the_installed_gymnasium():
    """Said, not failed, when Gymnasium differs: tests/test_continuous_dynamics.py replays the
    compiled dynamics against the installed Gymnasium, which is what could break the report."""
    import gymnasium

    made_with = json.loads(REPORT.read_text(encoding="utf-8"))["gymnasium_versions"]
    assert made_with and "unknown" not in made_with
    if made_with != [gymnasium.__version__]:
        pytest.skip(
            f"the committed continuous report was made with Gymnasium {', '.join(made_with)}, "
            f"{gymnasium.__version__} is installed; its compiled dynamics are replayed against "
            "the installed one by tests/test_continuous_dynamics.py"
        )
