"""What the checks of a scene return: the pairs in contact, distances [m] and instants [s]."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from dhkin._validate import FloatArray


@dataclass(frozen=True)
class Contact:
    """Two things in contact (or the closest two).

    Attributes:
        first: a robot link.
        second: another robot link (``kind == "self"``) or an obstacle (``"obstacle"``).
        kind: ``"self"`` or ``"obstacle"``.
        distance: signed distance [m] between their closest shapes (< 0: penetration depth);
            NaN when only the collision was checked.
    """

    first: str
    second: str
    kind: str
    distance: float

    def __str__(self) -> str:
        return f"{self.first} / {self.second}{_signed_mm(self.distance)}"


def _signed_mm(distance: float) -> str:
    """`` (+12.3 mm)`` for a signed distance [m]; below 0.1 mm two significant digits (a
    contact of 0.02 mm is not ``-0.0 mm``); empty for NaN."""
    if math.isnan(distance):
        return ""
    mm = distance * 1e3
    return f" ({mm:+.1f} mm)" if abs(mm) >= 0.1 or mm == 0 else f" ({mm:+.2g} mm)"


@dataclass(frozen=True)
class CollisionReport:
    """The result of :meth:`Scene.check` at one configuration.

    Attributes:
        collides: whether any checked pair is in contact.
        contacts: the pairs in contact (robot link, link or obstacle), in model order.
        min_distance: the smallest signed distance [m] over the checked pairs (NaN when the
            distances were not computed).
        closest: the pair at ``min_distance`` (None when not computed).
    """

    collides: bool
    contacts: tuple[Contact, ...]
    min_distance: float
    closest: Contact | None

    @property
    def links(self) -> tuple[str, ...]:
        """The robot links in contact, in order of first appearance."""
        names: dict[str, None] = {}
        for c in self.contacts:
            names[c.first] = None
            if c.kind == "self":
                names[c.second] = None
        return tuple(names)

    def __str__(self) -> str:
        if not self.collides:
            clear = (
                ""
                if math.isnan(self.min_distance)
                else (f", clearance {self.min_distance * 1e3:.1f} mm ({self.closest})")
            )
            return f"no collision{clear}"
        return "COLLIDES: " + "; ".join(str(c) for c in self.contacts)


@dataclass(frozen=True)
class BatchCollisionReport:
    """The result of :meth:`Scene.check_batch`: ``collides, min_distance = report``.

    Attributes:
        collides: ``(N,)`` bool, read-only.
        min_distance: ``(N,)`` signed minimum distances [m], read-only; NaN where not computed.
    """

    collides: np.ndarray
    min_distance: FloatArray

    def __iter__(self) -> Any:
        return iter((self.collides, self.min_distance))


@dataclass(frozen=True)
class PathCollisionReport:
    """The result of :meth:`Scene.check_path`.

    Attributes:
        collides: whether a contact was found.
        time: the first contact time [s] (None if none): colliding there, and free at the last
            checked instant before it, within :data:`CONTACT_TIME_FRACTION` × ``resolution`` of
            motion.
        q: the configuration at ``time`` [rad] (None if none).
        contacts: the pairs in contact at ``time``.
        time_free: the last instant checked free before ``time`` [s] (None if none).
        times: ``(k,)`` every instant checked [s], read-only.
        min_distance: the smallest signed distance [m] over the instants checked before the
            contact (the path's clearance when free).
        closest: the pair at ``min_distance``, and ``closest_time`` its instant [s].
        resolution: the largest motion of any robot point between two checked instants [m]
            (where the clearance was larger, the step was the clearance).
    """

    collides: bool
    time: float | None
    q: FloatArray | None
    contacts: tuple[Contact, ...]
    time_free: float | None
    times: FloatArray
    min_distance: float
    closest: Contact | None
    closest_time: float | None
    resolution: float

    @property
    def n_checks(self) -> int:
        """How many configurations were checked (the instants and the bisection's)."""
        return len(self.times)

    @property
    def links(self) -> tuple[str, ...]:
        return CollisionReport(self.collides, self.contacts, math.nan, None).links

    def __str__(self) -> str:
        if not self.collides:
            return (
                f"no collision along the path (clearance {self.min_distance * 1e3:.1f} mm at "
                f"t = {self.closest_time:.3f} s, {self.closest}; {self.n_checks} checks, "
                f"{self.resolution * 1e3:g} mm resolution)"
            )
        pairs = "; ".join(str(c) for c in self.contacts)
        return f"COLLIDES at t = {self.time:.4f} s: {pairs}"
