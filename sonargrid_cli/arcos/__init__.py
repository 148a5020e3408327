"""The AmigoBot ARCOS/AmigOS protocol as pure bytes: no port is opened here.

Why it is split this way (pyserial's "protocol apart from transport"):

- :mod:`.packet` frames, checksums and encodes client commands, and decodes
  them for a virtual robot, so ``sim/`` and a client speak identical bytes.
- :mod:`.sip` decodes (and, for a virtual robot, encodes) what the robot sends:
  the SYNC2 reply, the SIP, the CONFIGpac. Values stay in raw robot units,
  because the conversion factors depend on the robot.
- :mod:`.odometry` integrates SIP positions into a pose exactly as ARIA does,
  so logs recorded here agree with ARIA/RosAria poses.
- :mod:`.receiver` cuts verified packets out of a noisy byte stream; whatever
  owns the port (serial, pty, ``socket://``) feeds it with ``data_received``.

The specification and test vectors are in ``/work/shared/spec/arcos.md``.
"""

from . import errors, odometry, packet, receiver, sip
from .errors import *  # noqa: F401,F403  (each module's __all__ is its public API)
from .odometry import *  # noqa: F401,F403
from .packet import *  # noqa: F401,F403
from .packet import close, open  # noqa: F401  (arcos.open / arcos.close; see below)
from .receiver import *  # noqa: F401,F403
from .sip import *  # noqa: F401,F403

# ``open`` and ``close`` are importable as ``arcos.open`` / ``arcos.close`` but are in
# no ``__all__``: a star import must not hide the builtin ``open``.
__all__ = [name for module in (errors, packet, sip, odometry, receiver) for name in module.__all__
           if name != "ParameterError"]
