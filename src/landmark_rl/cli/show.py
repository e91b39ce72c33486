"""``landmark-rl show TARGET``: a domain's map with landmarks and goals marked, and its figures.

TARGET is one of the paper's domains, a MiniGrid layout (``minigrid:<env-id>?seed=N``), the path
of a map file
(:func:`landmark_rl.domains.load_map`) or of a Cassandra ``.POMDP`` file (:mod:`landmark_rl.io`;
drawn as one tile per state, its graph with a spectral layout). The text output is the map of
every phase and the lists of goal and landmark observations; ``--out DIR`` also writes
``domain_<domain>_map.png`` (Figure 2 style) and ``domain_<domain>_observation_graph.png``
(Figure 3 style), the names the report uses (:func:`landmark_rl.figures.figure_stem`); ``--svg``
adds SVG copies. ``--identify mdd|ddcf`` also runs that identifier once (SarsaLandmark with
discovery, the paper's parameters, ``--seed``, ``--episodes``), lists the landmarks it identified
against the ground truth and, with ``--out``, draws them: ``domain_<domain>_map_identified_<kind>``
marks identified landmarks ``L`` and ground-truth landmarks it missed ``L*``.
"""

from __future__ import annotations

import argparse
import re
from pathlib import Path

from landmark_rl.agents.params import MAX_EPISODES, check_positive_int
from landmark_rl.cli.options import TARGET_HELP, add_pomdp_arguments, nonempty, plural
from landmark_rl.cli.options import load_target as load_model
from landmark_rl.discovery import PRESET_NAMES
from landmark_rl.model import FinitePOMDP

#: ``show --out`` refuses, before any work, a model whose observation graph needs more sparse
#: products than this to compute (a 2048-state model with uniform T and O needs ~10^10) ...
MAX_GRAPH_WORK = 5 * 10**8
#: ... or could have more edges than this to draw (one line each).
MAX_GRAPH_EDGES = 10**6


#: A Sphinx role, ``:func:`~pkg.name``` or ``:ref:`text <target>```, and what it shows.
_ROLE = re.compile(r":[a-z]+(?::[a-z]+)?:`(?P<tilde>~?)(?P<body>[^`]+)`")
#: Inline markup: ``literal``, `default role`, **strong**, *emphasis* (not a bullet's ``* ``).
_LITERAL = re.compile(r"``(?P<body>[^`]+?)``")
_DEFAULT_ROLE = re.compile(r"(?<![`\w])`(?P<body>[^`\n]+?)`(?![`\w])")
_STRONG = re.compile(r"(?<![\w*])\*\*(?P<body>\S(?:[^*\n]*?\S)?)\*\*(?![\w*])")
_EMPHASIS = re.compile(r"(?<![\w*])\*(?P<body>\S(?:[^*\n]*?\S)?)\*(?![\w*])")
#: A Markdown heading (``## Description``) and a reST section underline (``-----``).
_HEADING = re.compile(r"^#{1,6}\s+(?P<title>\S.*?)\s*#*\s*$")
_UNDERLINE = re.compile(r"^([=\-~^\"'+*])\1{2,}\s*$")


def _role_text(match: re.Match[str]) -> str:
    body = match["body"]
    labelled = re.fullmatch(r"(?P<label>.+?)\s*<[^<>]+>", body)  # :ref:`text <target>`
    if labelled is not None:
        return labelled["label"]
    return body.rsplit(".", 1)[-1] if match["tilde"] else body


def _inline_text(line: str) -> str:
    line = _ROLE.sub(_role_text, line)
    line = _LITERAL.sub(lambda m: m["body"], line)
    line = _DEFAULT_ROLE.sub(lambda m: m["body"], line)
    line = _STRONG.sub(lambda m: m["body"], line)
    return _EMPHASIS.sub(lambda m: m["body"], line)


def card_text(card: str) -> str:
    """A model card (a docstring: Markdown headings, reST inline markup) as terminal text.

    Headings (``## Description``, or a title over a ``-----`` underline) become upper-case lines;
    Sphinx roles show their target (``:func:`~a.f``` as ``f``), ````literal````, `role`,
    ``**strong**`` and ``*emphasis*`` their text; a paragraph's closing ``::`` becomes ``:`` and
    the indented literal block after it is printed as written. The model's ``card`` itself is
    left as it is (it is the docstring the API documentation renders).
    """
    lines = card.splitlines()
    out: list[str] = []
    literal_indent: int | None = None  # inside a literal block: the indent of the line before
    for index, line in enumerate(lines):
        indent = len(line) - len(line.lstrip())
        if literal_indent is not None:
            if not line.strip() or indent > literal_indent:
                out.append(line)
                continue
            literal_indent = None
        following = lines[index + 1] if index + 1 < len(lines) else ""
        if _UNDERLINE.match(line) and out and out[-1].strip() and not indent:
            continue  # the title above it is already printed in upper case
        heading = _HEADING.match(line)
        if heading is not None:
            out.append(_inline_text(heading["title"]).upper())
            continue
        if (
            line.strip()
            and not indent
            and _UNDERLINE.match(following)
            and len(following.strip()) >= len(line.strip())
        ):
            out.append(_inline_text(line.strip()).upper())
            continue
        if line.rstrip().endswith("::"):
            literal_indent = indent
            stripped = line.rstrip()[:-2].rstrip()
            if not stripped:
                continue  # a lone ``::`` line only announces the block
            line = stripped + ":"
        out.append(_inline_text(line))
    return "\n".join(out)


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "show",
        help="print a domain's map with landmarks and goals marked; write its figures",
        description="Print a domain's map (every phase) with goals (G), landmarks (L) and extra "
        "landmarks (*, the paper's L*) marked; with --out, write the map and the observation "
        "transition graph as figures.",
    )
    parser.add_argument("domain", metavar="TARGET", help=TARGET_HELP)
    parser.add_argument(
        "--out",
        metavar="DIR",
        type=lambda text: Path(nonempty(text)),
        help="write domain_<domain>_map.png and domain_<domain>_observation_graph.png here",
    )
    parser.add_argument("--svg", action="store_true", help="with --out, also write SVG files")
    parser.add_argument("--card", action="store_true", help="also print the domain's model card")
    parser.add_argument(
        "--identify",
        choices=("mdd", "ddcf"),
        help="also run this identifier once and show the landmarks it identified",
    )
    parser.add_argument(
        "--discovery-preset",
        default=None,
        choices=PRESET_NAMES,
        help="with --identify, the identification preset: paper (the paper's, default), "
        "improved (designed on generated maps) or history (landmarks by a history-independence "
        "test; docs/semantics.md#history-preset)",
    )
    parser.add_argument(
        "--seed", type=int, default=0, help="with --identify, the run's seed (default 0)"
    )
    parser.add_argument(
        "--episodes",
        type=int,
        default=None,
        help="with --identify, episodes of the run (default: the domain's, else 2000)",
    )
    add_pomdp_arguments(parser)
    parser.set_defaults(handler=run)


def load_target(target: str, args: argparse.Namespace | None = None) -> tuple[FinitePOMDP, str]:
    """The model named by ``target`` (domain name, map or .POMDP file, MiniGrid layout) and a stem
    for file names (a MiniGrid layout's is its domain name, ``minigrid_<env-id>_seed<N>``)."""
    from landmark_rl import domains

    model = load_model(target, args)
    if domains.minigrid.is_minigrid_name(target) or target.startswith(("gym:", "generate:")):
        return model, model.name
    return model, target if target in domains.DOMAIN_NAMES else Path(target).stem


def observation_graph_cost(model: FinitePOMDP) -> tuple[float, float]:
    """Upper bounds (products, edges) of computing and drawing the observation graph, from the
    stored rows in one pass (see :func:`landmark_rl.model.observation_adjacency`)."""
    import numpy as np

    a, s, s2, _ = model.transition_triples()
    acting = ~model.terminal[s]
    a, s, s2 = a[acting], s[acting], s2[acting]
    seen_next = np.diff(model.sparse_observations.indptr).astype(np.float64)  # per s2·A + a
    per_state = np.bincount(
        s, weights=seen_next[s2 * model.n_actions + a], minlength=model.n_states
    )
    emitted = np.diff(model.emission_matrix.indptr).astype(np.float64)
    edges = float(np.sum(emitted * np.minimum(per_state, model.n_observations)))
    work = float(per_state.sum()) + edges
    return work, min(edges, float(model.n_observations) ** 2 / 2)


def check_graph_cost(model: FinitePOMDP) -> None:
    """LandmarkRLError when the observation graph figure would take too long (see the caps)."""
    from landmark_rl.errors import LandmarkRLError

    work, edges = observation_graph_cost(model)
    if work > MAX_GRAPH_WORK or edges > MAX_GRAPH_EDGES:
        raise LandmarkRLError(
            f"show --out: the observation graph of {model.name} needs about {work:.2g} sparse "
            f"products and may have {edges:.2g} edges, more than MAX_GRAPH_WORK="
            f"{MAX_GRAPH_WORK:.0e} or MAX_GRAPH_EDGES={MAX_GRAPH_EDGES:.0e}; no figure drawn "
            "(show without --out prints the map)"
        )


def run(args: argparse.Namespace) -> int:
    from landmark_rl import figures
    from landmark_rl.errors import LandmarkRLError

    if not args.identify and (
        args.episodes is not None or args.seed != 0 or args.discovery_preset is not None
    ):
        # Checked before any work: without --identify nothing runs, so they would be ignored.
        given = "--episodes" if args.episodes is not None else "--seed"
        if args.discovery_preset is not None:
            given = "--discovery-preset"
        raise LandmarkRLError(f"{given} is an option of --identify mdd|ddcf; give both or neither")
    if args.seed < 0:  # checked before the map is printed and before --identify's run
        raise LandmarkRLError(f"--seed must be a non-negative integer, got {args.seed}")
    if args.episodes is not None:
        check_positive_int("--episodes", args.episodes, MAX_EPISODES)
    if args.svg and args.out is None:
        raise LandmarkRLError("--svg has no effect without --out DIR (no figure is written)")
    if args.out is not None:
        from landmark_rl.files import check_output_directory

        check_output_directory(args.out)
    model, stem = load_target(args.domain, args)
    if args.out is not None:  # refuse before printing the map and before --identify's run
        figures.check_figure_size(model)
        check_graph_cost(model)
        from landmark_rl.files import check_output_file

        # Every figure's path, not only the folder: a folder in the way of the second figure
        # would otherwise be found after the first was written.
        for paths in _figure_paths(stem, args).values():
            for path in paths:
                check_output_file(path, "--out")
    print(
        f"{model.name}: {plural(model.n_states, 'state')}, {plural(model.n_actions, 'action')}, "
        f"{plural(model.n_observations, 'observation')}, "
        f"{plural(len(model.landmark_states), 'landmark state')} "
        f"({plural(len(model.landmark_observations), 'landmark observation')}), "
        f"{plural(int(model.goal.sum()), 'goal state')}"
    )
    print()
    if model.n_states > figures.MAX_FIGURE_STATES:
        # A map of a million states is megabytes of text: say so instead of printing it.
        print(
            f"(map not printed: {model.n_states} states, more than the figures and the text map "
            f"show, MAX_FIGURE_STATES={figures.MAX_FIGURE_STATES})"
        )
    else:
        print(figures.describe(model))
    if args.card:
        print()
        # A map file or a generated layout has no card: said, not left to a silent absence.
        print(card_text(model.card).rstrip() if model.card else "(no model card for this target)")
    identified = _identify(model, args) if args.identify else None
    if args.out is not None:
        written = []
        for paths in _figure_paths(stem, args).values():
            written.append(figures.plot_domain(model, paths[0]))
            written.append(figures.plot_observation_graph(model, paths[1]))
            if identified is not None:
                title = (
                    f"{model.name}: landmarks identified by {args.identify.upper()} "
                    f"(seed {args.seed}): L identified, L* ground truth missed"
                )
                written.append(figures.plot_domain(identified, paths[2], title=title))
        print()
        for path in written:
            print(f"wrote {path}")
    return 0


def _figure_paths(stem: str, args: argparse.Namespace) -> dict[str, list[Path]]:
    """The figures ``show --out`` writes, per suffix: the map, the observation graph and, with
    ``--identify``, the map of what was identified."""
    from landmark_rl import figures

    map_stem = figures.figure_stem(stem, "map")
    graph_stem = figures.figure_stem(stem, "observation graph")
    out = Path(args.out)
    paths = {}
    for suffix in [".png", ".svg"] if args.svg else [".png"]:
        paths[suffix] = [out / f"{map_stem}{suffix}", out / f"{graph_stem}{suffix}"]
        if args.identify:
            paths[suffix].append(out / f"{map_stem}_identified_{args.identify}{suffix}")
    return paths


def _identify(model: FinitePOMDP, args: argparse.Namespace) -> FinitePOMDP:
    """Run ``--identify`` once; print its landmarks; the model with them as the designer set."""
    import math

    from landmark_rl.agents import learn
    from landmark_rl.discovery import DiscoveryParams
    from landmark_rl.errors import LandmarkRLError

    if args.seed < 0:
        raise LandmarkRLError(f"--seed must be a non-negative integer, got {args.seed}")
    preset = args.discovery_preset or "paper"
    result = learn(
        model,
        f"sarsa_landmark_{args.identify}",
        episodes=args.episodes,
        seed=args.seed,
        discovery=DiscoveryParams.preset(preset),
    )
    found = {int(o) for o in result.landmarks}
    # Precision and recall as run and the report count them: goal observations left out of both
    # sets (docs/decisions.md#precision-recall).
    goals = {int(o) for o in model.goal_observations}
    truth = {int(o) for o in model.landmark_observations} - goals
    hits = len((found - goals) & truth)
    head = (
        f"{args.identify.upper()} ({preset} preset, seed {args.seed}, "
        f"{plural(result.episodes, 'episode')}): "
    )
    print()
    if not found:
        # Precision is 0/0 then: say so rather than print nan.
        print(f"{head}nothing identified ({plural(len(truth), 'ground-truth landmark')} missed)")
    else:
        stats = result.discovery
        precision = "n/a" if math.isnan(stats.precision) else f"{stats.precision:.2f}"
        recall = "n/a" if math.isnan(stats.recall) else f"{stats.recall:.2f}"
        print(
            f"{head}{plural(len(found), 'landmark observation')} identified, {hits} of them "
            f"ground truth (precision {precision}, recall {recall} of {len(truth)}; goals "
            "excluded)"
        )
    names = [model.observation_names[o] for o in sorted(found)]
    if names:
        shown = ", ".join(names[:12]) + (f", … ({len(names) - 12} more)" if len(names) > 12 else "")
        print(f"identified: {shown}")
    return model.replace(designer_landmarks=tuple(sorted(found)))
