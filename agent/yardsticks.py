"""The scripted drivers, one table: the yardsticks every study tests beside its agents
(built in :mod:`agent.evaluate.drivers`, reported by :mod:`agent.analyse.worth`).

A new scripted driver is a row here and a branch of ``drivers.make_driver``.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class DriverRow:
    """One scripted driver of the test protocol (``test.reference_drivers``)."""

    name: str
    #: What it reads and does, for the report.
    text: str
    #: Whether its env carries the uncertainty one-hot.
    informed: bool = False
    #: Whether it drives at a speed the protocol searches for on validation seeds
    #: (``test.blind_search``).
    searched: bool = False


#: Every scripted driver, in the report's order.
DRIVERS: tuple[DriverRow, ...] = (
    DriverRow("idm_true", "IDM on the true gap"),
    DriverRow("idm_mask", "IDM on the gap it sees in the perceived mask"),
    DriverRow("idm_informed", "IDM on the mask that reads the uncertainty one-hot: told a "
              "case that hides f1, it follows a worst-case phantom of f1, which starts at "
              "its own bumper while f1 has not been seen, so told such a case for a whole "
              "episode (a, c, d) it creeps and never arrives: its yardstick is the MPC",
              informed=True),
    DriverRow("blind_best", "blind: holds the constant speed of the best mean return on "
              "the validation seeds", searched=True),
)
BY_NAME: dict[str, DriverRow] = {row.name: row for row in DRIVERS}
NAMES: tuple[str, ...] = tuple(BY_NAME)
#: The blind yardstick and the informed one (the worth section's arithmetic).
BLIND_BEST, IDM_INFORMED, IDM_MASK, IDM_TRUE = "blind_best", "idm_informed", "idm_mask", "idm_true"


def described(names: tuple[str, ...] | list[str]) -> str:
    """The drivers ``names`` with what each reads and does, for a report's sentence."""
    return "; ".join(f"`{name}` ({BY_NAME[name].text})" for name in names)
