"""Link faults of the virtual robot: corrupted bytes, dropped packets, a link that goes away.

``--faults corrupt=0.05,drop=0.05,disconnect_after=3`` becomes a :class:`FaultSpec`;
a :class:`FaultInjector` applies it to each outgoing packet with its own seeded
random stream, so a seed gives the same faults for the same packet sequence.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError

__all__ = ["FaultSpec", "FaultInjector", "parse_faults", "INTACT", "CORRUPT", "DROP", "SILENT"]

#: What happened to one outgoing packet.
INTACT, CORRUPT, DROP, SILENT = "intact", "corrupt", "drop", "silent"


@dataclass(frozen=True)
class FaultSpec:
    """Fault rates and timing.

    Attributes
    ----------
    corrupt : float
        Fraction of packets with one byte flipped (0..1).
    drop : float
        Fraction of packets not sent at all (0..1).
    disconnect_after : float or None
        Seconds after each OPEN after which the link goes away (None: never).
    silence : float
        How long it stays away, seconds; more than the 2 s a client waits
        before declaring the link lost.
    """

    corrupt: float = 0.0
    drop: float = 0.0
    disconnect_after: float | None = None
    silence: float = 3.0

    def __post_init__(self):
        for name in ("corrupt", "drop"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and 0.0 <= v <= 1.0):
                raise ParameterError(f"fault {name} must be a rate in 0..1, got {v!r}")
        if self.disconnect_after is not None and not (
            math.isfinite(self.disconnect_after) and self.disconnect_after > 0
        ):
            raise ParameterError(f"fault disconnect_after must be > 0 seconds, got {self.disconnect_after!r}")
        if not (math.isfinite(self.silence) and self.silence > 0):
            raise ParameterError(f"fault silence must be > 0 seconds, got {self.silence!r}")

    @property
    def any(self) -> bool:
        return bool(self.corrupt or self.drop or self.disconnect_after)


def parse_faults(text: str | None) -> FaultSpec:
    """Parse ``corrupt=RATE,drop=RATE,disconnect_after=S[,silence=S]``.

    Examples
    --------
    >>> parse_faults("corrupt=0.1,disconnect_after=4")
    FaultSpec(corrupt=0.1, drop=0.0, disconnect_after=4.0, silence=3.0)
    """
    if text is None or not text.strip():
        return FaultSpec()
    values = {}
    known = ("corrupt", "drop", "disconnect_after", "silence")
    for item in text.split(","):
        key, sep, value = item.partition("=")
        key = key.strip()
        if not sep or key not in known:
            raise ParameterError(f"unknown fault {item.strip()!r} (use {', '.join(k + '=...' for k in known)})")
        if key in values:
            raise ParameterError(f"fault {key} is given twice ({key}={values[key]:g} and {item.strip()}): give it once")
        try:
            values[key] = float(value)
        except ValueError:
            raise ParameterError(f"fault {key}: {value.strip()!r} is not a number") from None
    return FaultSpec(**values)


class FaultInjector:
    """Decide the fate of each outgoing packet.

    Parameters
    ----------
    spec : FaultSpec
    rng : numpy.random.Generator
        The injector's own stream (the robot's sonar noise does not share it).
    """

    def __init__(self, spec: FaultSpec, rng: np.random.Generator):
        self.spec = spec
        self.rng = rng
        self.counts = {INTACT: 0, CORRUPT: 0, DROP: 0, SILENT: 0}
        self._opened_at: float | None = None
        self._silent_until: float | None = None

    def link_opened(self, now: float) -> None:
        """The client sent OPEN: the disconnect timer starts."""
        if self._silent_until is None:
            self._opened_at = now

    def silent(self, now: float) -> bool:
        """Whether the link is away at ``now`` (starts the silence when it is due)."""
        spec = self.spec
        if self._silent_until is not None:
            if now < self._silent_until:
                return True
            self._silent_until = None
            self._opened_at = None
            return False
        if spec.disconnect_after is not None and self._opened_at is not None:
            if now - self._opened_at >= spec.disconnect_after:
                self._silent_until = now + spec.silence
                return True
        return False

    def apply(self, packet: bytes, now: float) -> tuple[bytes | None, str]:
        """The bytes to send for ``packet`` (None: nothing) and what was done to it."""
        if self.silent(now):
            kind, out = SILENT, None
        elif self.spec.drop and self.rng.random() < self.spec.drop:
            kind, out = DROP, None
        elif self.spec.corrupt and self.rng.random() < self.spec.corrupt:
            raw = bytearray(packet)
            i = int(self.rng.integers(len(raw)))
            raw[i] ^= int(self.rng.integers(1, 256))
            kind, out = CORRUPT, bytes(raw)
        else:
            kind, out = INTACT, packet
        self.counts[kind] += 1
        return out, kind
