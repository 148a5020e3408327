"""``sonargrid record``: capture sonar logs from an AmigoBot (or MobileSim, or ``sim-robot``).

- :mod:`.link`: open a port by name or URL; the ARIA handshake as a state machine;
- :mod:`.decoder`: received bytes -> packets -> SIPs -> log rows (shared with replay);
- :mod:`.driver`: a scripted drive with a safety stop;
- :mod:`.session`: the recording loop (keep-alive, reconnect, clean shutdown);
- :mod:`.replay`: the ``--raw`` capture format and ``--replay``.
"""

from .decoder import LogDecoder, ProtocolError, profile_for_subclass
from .driver import ScriptedDriver
from .link import Handshake, PortError, open_port
from .replay import RawWriter, read_raw, replay
from .session import Recorder, RecordSummary, StatusLine

__all__ = [
    "LogDecoder", "ProtocolError", "profile_for_subclass", "ScriptedDriver", "Handshake", "PortError",
    "open_port", "RawWriter", "read_raw", "replay", "Recorder", "RecordSummary", "StatusLine",
]
