"""``landmark-rl domains``: the paper's Table 1, our models beside the paper's numbers.

``landmarks`` counts the ground-truth landmark states (states emitting an observation that exactly
one place emits, goals included; docs/semantics.md#landmarks). ``designer`` counts the states
emitting an observation of the designer set SarsaLandmark is given. A row matches when states,
actions, observations and landmarks all equal the paper's; where a domain departs,
``landmark_rl.domains.TABLE1_NOTES`` says why and the listing shows it.
"""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

from landmark_rl import domains
from landmark_rl.model import FinitePOMDP

_FIELDS = ("states", "actions", "observations", "landmarks")


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "domains",
        help="list the five domains with their Table 1 numbers beside the paper's",
        description="List the paper's five domains: our |S|, |A|, |Ω| and landmark states beside "
        "Table 1 of the paper, and whether they match.",
    )
    parser.add_argument("--json", action="store_true", help="print a JSON list instead of a table")
    parser.set_defaults(handler=run)


def designer_landmark_states(model: FinitePOMDP) -> int:
    """How many states emit an observation of the designer landmark set."""
    return len(model.designer_landmark_states)


def table1_rows() -> list[dict[str, Any]]:
    """One row per domain: our numbers, the paper's, ``matches`` and the note, as plain data."""
    notes = getattr(domains, "TABLE1_NOTES", {})
    rows = []
    for name in domains.DOMAIN_NAMES:
        model = domains.load_domain(name)
        ours = {
            "states": model.n_states,
            "actions": model.n_actions,
            "observations": model.n_observations,
            "landmarks": len(model.landmark_states),
        }
        paper = {key: int(domains.PAPER_TABLE1[name][key]) for key in _FIELDS}
        rows.append(
            {
                "name": name,
                **ours,
                "designer_landmark_states": designer_landmark_states(model),
                "landmark_observations": len(model.landmark_observations),
                "goal_states": int(model.goal.sum()),
                "paper": paper,
                "matches": all(ours[key] == paper[key] for key in _FIELDS),
                "mismatched": [key for key in _FIELDS if ours[key] != paper[key]],
                "note": notes.get(name, ""),
                "gym_id": domains.GYM_IDS.get(name, ""),
            }
        )
    return rows


def run(args: argparse.Namespace) -> int:
    rows = table1_rows()
    if args.json:
        json.dump(rows, sys.stdout, indent=2)
        sys.stdout.write("\n")
        return 0
    # rich loads only when a table is printed (not when the CLI starts).
    from rich.console import Console
    from rich.table import Table

    table = Table(title="Table 1: domains (ours | paper)", title_justify="left")
    table.add_column("domain")
    for label in ("|S|", "|A|", "|Ω|", "landmarks"):
        table.add_column(label, justify="right")
    table.add_column("designer", justify="right")
    for label in ("|S|", "|A|", "|Ω|", "landmarks"):
        table.add_column(f"paper {label}", justify="right")
    table.add_column("match")
    for row in rows:
        ours = [
            str(row[key]) if key not in row["mismatched"] else f"[bold red]{row[key]}[/]"
            for key in _FIELDS
        ]
        verdict = (
            "[green]yes[/]" if row["matches"] else f"[red]no[/] ({', '.join(row['mismatched'])})"
        )
        table.add_row(
            row["name"], *ours, str(row["designer_landmark_states"]),
            *(str(row["paper"][key]) for key in _FIELDS),
            verdict,
        )  # fmt: skip
    console = Console(width=None if sys.stdout.isatty() else 160, highlight=False)
    console.print(table)
    console.print(
        "landmarks: states emitting a landmark observation (emitted by one place only), goals "
        "included; designer: states emitting an observation SarsaLandmark is given."
    )
    for row in rows:
        if row["note"]:
            console.print(f"note, {row['name']}: {row['note']}")
    return 0
