"""The two bundles a :class:`~landmark_rl.model.FinitePOMDP` takes besides its arrays.

* :class:`ModelNames` — what its states, actions and observations are called (part of the
  fingerprint: names appear in results and in landmark sets);
* :class:`Presentation` — how it is shown to people: its name in listings, its grid drawing, its
  model card. None of these changes a run, so none enters the fingerprint.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from landmark_rl.model.layout import GridLayout
from landmark_rl.model.sparse import ModelError


@dataclass(frozen=True)
class ModelNames:
    """The names of a model's states, actions and observations.

    Any part left ``None`` gets the default names ``s0, s1, ...``, ``a0, ...``, ``o0, ...``. The
    model checks the counts and that no name repeats; :attr:`FinitePOMDP.names
    <landmark_rl.model.FinitePOMDP.names>` gives them back as tuples.

    Attributes:
        states: one name per state, or ``None``.
        actions: one name per action, or ``None``.
        observations: one name per observation, or ``None``.

    Raises:
        ModelError: a part is a single string (which would read as one name per character) or
            not a sequence.
    """

    states: Sequence[str] | None = None
    actions: Sequence[str] | None = None
    observations: Sequence[str] | None = None

    def __post_init__(self) -> None:
        for part in ("states", "actions", "observations"):
            value = getattr(self, part)
            if value is not None and (isinstance(value, str) or not hasattr(value, "__len__")):
                raise ModelError(
                    f"ModelNames.{part}: expected a sequence of names or None, "
                    f"found {type(value).__name__}"
                )


@dataclass(frozen=True)
class Presentation:
    """How a model is shown to people; nothing here changes an episode or the fingerprint.

    Attributes:
        name: a short name for listings, reports and file headers.
        layout: a :class:`GridLayout` for grid worlds, used by figures and renderers; the model
            checks that it places every state.
        card: the domain's model card (markdown), empty when it has none.

    Raises:
        ModelError: a part has the wrong type.
    """

    name: str = "pomdp"
    layout: GridLayout | None = None
    card: str = ""

    def __post_init__(self) -> None:
        if not isinstance(self.name, str):
            raise ModelError(
                f"Presentation.name: expected a string, found {type(self.name).__name__}"
            )
        if self.layout is not None and not isinstance(self.layout, GridLayout):
            raise ModelError(
                "Presentation.layout: expected a GridLayout or None, "
                f"found {type(self.layout).__name__}"
            )
        if not isinstance(self.card, str):
            raise ModelError(
                f"Presentation.card: expected a string, found {type(self.card).__name__}"
            )
