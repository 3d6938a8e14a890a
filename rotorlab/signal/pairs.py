"""Probe pairing: which probes of a recording measure one orbit (docs/order-tracking.md)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # pragma: no cover
    from rotorlab.io import Recording

__all__ = ["orthogonal_pairs"]


def orthogonal_pairs(recording: Recording, probes: Sequence[str]) -> list[tuple[str, str]]:
    """Probe pairs at the same axial position with directions 60-120 deg apart.

    Parameters
    ----------
    recording
        The recording whose :attr:`~rotorlab.io.Recording.probes` give direction and
        axial position.
    probes
        Candidate probe names, in the order pairs are searched; a probe joins at
        most one pair. Probes without a stated axial position count as being at the
        same position; probes without a direction are never paired.

    Returns
    -------
    list of (str, str)
        The pairs, first probe first (the order of ``probes``).
    """
    pairs = []
    used: set[str] = set()
    for i, a in enumerate(probes):
        for b in probes[i + 1 :]:
            pa, pb = recording.probes[a], recording.probes[b]
            if a in used or b in used:
                continue
            if not (np.isfinite(pa.direction_deg) and np.isfinite(pb.direction_deg)):
                continue
            same_x = (
                not np.isfinite(pa.axial_position_m) and not np.isfinite(pb.axial_position_m)
            ) or (abs(pa.axial_position_m - pb.axial_position_m) < 1e-6)
            sep = abs((pb.direction_deg - pa.direction_deg + 180.0) % 360.0 - 180.0)
            if same_x and 60.0 <= sep <= 120.0:
                pairs.append((a, b))
                used.update((a, b))
    return pairs
