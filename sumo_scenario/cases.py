"""The perception cases, one table: every list, type, label, colour and order of cases in
the env, the tables, the report, the figures and the CLI is derived from :data:`CASES`.

A new case is one row. A removal case says which vehicles it hides (:data:`HIDES`); a
failure case acts on the mask instead (``sumo_scenario.failures``) and needs its
parameters there. Its place in the uncertainty one-hot follows the rows' order.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

#: Which vehicles a removal case hides, as bits of :func:`perturbation.hide`'s flags:
#: ``f1`` the nearest ahead in the ego lane, ``behind``/``ahead`` every other ego-lane
#: vehicle behind/ahead of the ego, ``all`` every vehicle but the ego, in any lane.
HIDES = {"f1": 1, "behind": 2, "ahead": 4, "all": 8}

Kind = Literal["correct", "removal", "failure", "mixed", "control"]


@dataclass(frozen=True)
class CaseRow:
    """One perception case."""

    #: The name configs, tables and the CLI use.
    letter: str
    #: What the agent perceives, in a few words.
    label: str
    #: ``correct`` (nothing hidden), ``removal`` (vehicles hidden), ``failure`` (the
    #: mask corrupted: ``sumo_scenario.failures``), ``mixed`` (the MPC, switching between
    #: fixed cases), ``control`` (a test control, not a training perception).
    kind: Kind
    #: The paper's code (V visible, X invisible, E ego; order b, E, f1, f2), if a paper case.
    code: str = ""
    #: A short name for cases without a code (``label`` shows it beside the letter).
    tag: str = ""
    #: Matplotlib colour in figures and videos.
    colour: str = "#999999"
    #: Which vehicles it hides (keys of :data:`HIDES`).
    hides: tuple[str, ...] = ()
    #: Whether it has its own entry in the uncertainty one-hot (removal cases always;
    #: failure cases when listed in ``env.failures.extra_cases``).
    informed: bool = False
    #: Whether the MPC draws it by default (``env.mpc.cases``).
    in_mpc: bool = False
    #: Whether a test may run it as a case of its own (``test.cases``).
    tested: bool = True
    #: Whether the env takes it as a fixed perception (``perception``).
    perception: bool = True


#: Every case, in the order of the report, its tables and figures.
CASES: tuple[CaseRow, ...] = (
    CaseRow("a", "f1 hidden", "removal", code="VEXV", colour="#e41a1c", hides=("f1",),
            informed=True, in_mpc=True),
    CaseRow("b", "every vehicle behind hidden", "removal", code="XEVV", colour="#ff7f00",
            hides=("behind",), informed=True, in_mpc=True),
    CaseRow("c", "every vehicle ahead hidden", "removal", code="VEXX", colour="#984ea3",
            hides=("ahead",), informed=True, in_mpc=True),
    CaseRow("d", "every other ego-lane vehicle hidden", "removal", code="XEXX",
            colour="#377eb8", hides=("behind", "ahead"), informed=True, in_mpc=True),
    CaseRow("e", "correct perception", "correct", code="VEVV", colour="#4daf4a",
            in_mpc=True),
    CaseRow("g", "a ghost car in the ego lane", "failure", tag="ghost", colour="#f781bf",
            tested=False),
    CaseRow("p", "ego-lane cars displaced", "failure", tag="position error",
            colour="#999999", tested=False),
    CaseRow("x", "cells dropped", "failure", tag="cell dropout", colour="#ffff33",
            tested=False),
    CaseRow("mpc", "cases a-e switched at random", "mixed", tag="MPC", colour="black"),
    CaseRow("s4", "condition 4 (the paper's scenario 4): the informed agent on e, told zeros",
            "control",
            tag="VEVV, info 0", colour="grey", perception=False),
    CaseRow("blind", "every vehicle but the ego hidden", "control", colour="#a65628",
            hides=("all",)),
)
BY_LETTER: dict[str, CaseRow] = {row.letter: row for row in CASES}

#: The fixed cases (a perception held for a whole episode, or an MPC interval's).
FIXED: tuple[str, ...] = tuple(r.letter for r in CASES if r.kind in ("correct", "removal",
                                                                      "failure"))
#: What the env takes as ``perception``.
PERCEPTIONS: tuple[str, ...] = tuple(r.letter for r in CASES if r.perception)
#: The cases a test runs as cases of their own (``test.cases``).
TESTED: tuple[str, ...] = tuple(r.letter for r in CASES if r.tested and r.perception)
#: The failure cases (each with an entry in the one-hot only when listed).
FAILURES: tuple[str, ...] = tuple(r.letter for r in CASES if r.kind == "failure")
#: The cases with an entry in the uncertainty one-hot always, in order.
ONE_HOT_ORDER: tuple[str, ...] = tuple(r.letter for r in CASES if r.informed)
#: The cases the MPC draws by default.
MPC_CASES: tuple[str, ...] = tuple(r.letter for r in CASES if r.in_mpc)
#: The removal cases that hide f1, the nearest vehicle ahead (the gallery's and the
#: redundancy diagnostic's "f1 hidden").
HIDES_F1: tuple[str, ...] = tuple(r.letter for r in CASES if r.kind == "removal"
                                  and {"f1", "ahead"} & set(r.hides))
#: The paper's cases by letter → code.
CASE_CODES: dict[str, str] = {r.letter: r.code for r in CASES if r.code}
#: Report and figure order.
ORDER: tuple[str, ...] = tuple(r.letter for r in CASES)
COLOURS: dict[str, str] = {r.letter: r.colour for r in CASES}
BLIND = "blind"
MPC = "mpc"
CONDITION4 = "s4"


#: Each case's bits of :data:`HIDES` (looked up at every env step).
_FLAGS: dict[str, int] = {r.letter: sum(HIDES[h] for h in r.hides) for r in CASES}


def hide_flags(case: str) -> int:
    """The bits of :data:`HIDES` that ``case`` hides (0: none; an unknown name too)."""
    return _FLAGS.get(case, 0)


def label(case: str) -> str:
    """How figures and tables name a case: ``a (VEXV)``, ``mpc (MPC)``, the letter for
    a case without a code."""
    row = BY_LETTER.get(case)
    short = (row.code or row.tag) if row else ""
    return f"{case} ({short})" if short else case


def ordered(present) -> list[str]:
    """The cases in ``present`` in the table's order, any not in the table after them
    (sorted): nothing present is left out of a report or figure."""
    present = set(present)
    return [c for c in ORDER if c in present] + sorted(present - set(ORDER))


def describe(case: str) -> str:
    """A case's letter and what it means, for help texts."""
    row = BY_LETTER.get(case)
    return f"{case}: {row.label}" if row else case
