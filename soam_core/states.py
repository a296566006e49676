"""The eight unit states of a SOAM and the derived state sets ([P09] §IV.A, Fig. 7).

States are stored as ``int8`` in the network arrays; :class:`UnitState` gives
them names.  The numeric values are part of the public contract (snapshots,
PLY ``state`` property, CSV columns) and never change.
"""

from __future__ import annotations

from enum import IntEnum

import numpy as np


class UnitState(IntEnum):
    """State of one unit (the paper's Fig. 7 state machine)."""

    ACTIVE = 0
    """Fresh unit, firing counter still above the habituation threshold T_f."""
    HABITUATED = 1
    """Firing counter below T_f (the unit has won about 9 times)."""
    CONNECTED = 2
    """Habituated, and no neighbour is ACTIVE; link not yet a disk."""
    HALF_DISK = 3
    """Link is a single path (a half-disk neighbourhood)."""
    DISK = 4
    """Link is a single cycle of 4 or more units (k = 2) / two units (k = 1)."""
    BOUNDARY = 5
    """Half-disk whose neighbours are all regular."""
    PATCH = 6
    """Disk whose neighbours are all regular: the stable state."""
    SINGULAR = 7
    """Link is neither a disk nor a half-disk: the local density is too low."""


N_STATES = len(UnitState)
STATE_NAMES = tuple(s.name.lower() for s in UnitState)

#: Regular states ([P09]): their winners are exempt from aging and
#: dishabituate their insertion threshold back towards R.
REGULAR_STATES = (UnitState.DISK, UnitState.HALF_DISK, UnitState.PATCH, UnitState.BOUNDARY)


#: The state colours of the lab's GUI ([JS] ``SOAMStateColorCodes``; spec §5.4),
#: which match the paper's Fig. 7 and Fig. 11, as RGB 0–255.  The green is
#: darkened a little so that it reads on a white chart background.
STATE_RGB: dict[UnitState, tuple[int, int, int]] = {
    UnitState.ACTIVE: (0, 255, 255),        # cyan
    UnitState.HABITUATED: (0, 200, 0),      # green
    UnitState.CONNECTED: (255, 255, 0),     # yellow
    UnitState.HALF_DISK: (255, 0, 255),     # magenta
    UnitState.DISK: (255, 0, 0),            # red
    UnitState.BOUNDARY: (159, 0, 159),      # purple
    UnitState.PATCH: (191, 0, 0),           # dark red
    UnitState.SINGULAR: (0, 0, 255),        # blue
}


def count_states(states: np.ndarray) -> np.ndarray:
    """(8,) int64 count of units per state."""
    return np.bincount(np.asarray(states, dtype=np.int64), minlength=N_STATES)[:N_STATES]
