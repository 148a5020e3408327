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

from .errors import ArcosError, DecodeError, FrameError
from .odometry import (
    ANGLE_CONV_FACTOR,
    HEADING_UNITS,
    OdometryIntegrator,
    Pose,
    unwrap_heading_delta,
    unwrap_xy_delta,
)
from .packet import (
    HOSTBAUD_CODES,
    MAX_COUNT,
    MAX_PACKET_BYTES,
    SYNC_BYTES,
    Command,
    CommandPacket,
    Packet,
    battery_info,
    checksum,
    close,
    config,
    decode_command,
    dhead,
    e_stop,
    enable,
    encode_command,
    frame,
    head,
    hostbaud,
    move,
    open,
    parse_frame,
    pulse,
    rvel,
    seta,
    seto,
    setra,
    setrv,
    setv,
    sonar,
    sonar_cycle,
    stop,
    sync0,
    sync1,
    sync2,
    vel,
)
from .receiver import PacketReceiver
from .sip import (
    CONFIG_ID,
    SIP_MOVING,
    SIP_STOPPED,
    SYNC2_ID,
    ConfigPacket,
    Sip,
    SonarReading,
    Sync2Reply,
    decode_config,
    decode_sip,
    decode_sync2_reply,
    encode_config,
    encode_sip,
    encode_sync2_reply,
    is_sip,
)

# ``open`` and ``close`` are importable as ``arcos.open`` / ``arcos.close`` but
# are not in ``__all__``: a star import must not hide the builtin ``open``.
__all__ = [
    "ArcosError",
    "FrameError",
    "DecodeError",
    # packet
    "SYNC_BYTES",
    "MAX_PACKET_BYTES",
    "MAX_COUNT",
    "HOSTBAUD_CODES",
    "Command",
    "Packet",
    "CommandPacket",
    "checksum",
    "frame",
    "parse_frame",
    "encode_command",
    "decode_command",
    "pulse",
    "sync0",
    "sync1",
    "sync2",
    "enable",
    "seta",
    "setv",
    "seto",
    "move",
    "setrv",
    "vel",
    "head",
    "dhead",
    "config",
    "rvel",
    "setra",
    "sonar",
    "stop",
    "sonar_cycle",
    "hostbaud",
    "e_stop",
    "battery_info",
    # sip
    "SIP_STOPPED",
    "SIP_MOVING",
    "SYNC2_ID",
    "CONFIG_ID",
    "SonarReading",
    "Sync2Reply",
    "Sip",
    "ConfigPacket",
    "is_sip",
    "decode_sync2_reply",
    "encode_sync2_reply",
    "decode_sip",
    "encode_sip",
    "decode_config",
    "encode_config",
    # odometry
    "ANGLE_CONV_FACTOR",
    "HEADING_UNITS",
    "Pose",
    "OdometryIntegrator",
    "unwrap_xy_delta",
    "unwrap_heading_delta",
    # receiver
    "PacketReceiver",
]
