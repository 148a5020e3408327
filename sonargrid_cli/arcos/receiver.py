"""A streaming ARCOS receiver: a buffer plus a loop, fed with whatever bytes arrive.

Like pyserial's ``serial.threaded.FramedPacket``, it never touches a port: the
transport's reader calls :meth:`PacketReceiver.data_received` with each chunk
and gets back the packets completed by it. It hunts for ``FA FB``, waits for
COUNT bytes, verifies the checksum and, on any failure, gives up only the
``FA`` of the bad frame and hunts again from the next byte, so a real packet
hidden in garbage (or inside a frame with a corrupt COUNT) is still found.
"""

from __future__ import annotations

from .errors import ParameterError
from .packet import MAX_COUNT, MIN_COUNT, Packet, checksum

__all__ = ["PacketReceiver"]

_SYNC0 = 0xFA


class PacketReceiver:
    """Cut verified ARCOS packets out of a byte stream.

    Parameters
    ----------
    max_count : int, optional
        Largest COUNT accepted (255, as ARIA; 197 keeps to 200-byte packets).
        Frames with COUNT below 3 or above this are treated as junk.
    on_packet : callable, optional
        Called with each :class:`~sonargrid_cli.arcos.packet.Packet` as it is
        found, in addition to being returned.

    Attributes
    ----------
    packets : int
        Verified packets delivered.
    bad_checksums : int
        Complete frames dropped for a bad checksum.
    bad_counts : int
        ``FA FB`` headers dropped for a COUNT out of range.
    abandoned : int
        Partial frames given up by :meth:`flush` (a gap in the stream).
    junk_bytes : int
        Bytes discarded: everything not part of a delivered packet, including
        the ``FA`` of every bad frame. After :meth:`flush`,
        ``junk_bytes + bytes in delivered packets == bytes fed``.

    Examples
    --------
    >>> rx = PacketReceiver()
    >>> rx.data_received(b"WMS2\\r\\xfa\\xfb\\x03\\x1d")
    []
    >>> rx.data_received(b"\\x00\\x1d")
    [Packet(id=29, data=b'')]
    >>> rx.junk_bytes
    5
    """

    def __init__(self, max_count: int = MAX_COUNT, on_packet=None):
        if not MIN_COUNT <= max_count <= MAX_COUNT:
            raise ParameterError(f"max_count must be in {MIN_COUNT}..{MAX_COUNT}, got {max_count}")
        self.max_count = max_count
        self.on_packet = on_packet
        self.buffer = bytearray()
        self.packets = 0
        self.bad_checksums = 0
        self.bad_counts = 0
        self.abandoned = 0
        self.junk_bytes = 0

    @property
    def pending(self) -> int:
        """Bytes held back, waiting for the rest of a frame."""
        return len(self.buffer)

    def data_received(self, data: bytes) -> list[Packet]:
        """Add bytes from the transport; return the packets they complete, in order."""
        self.buffer.extend(data)
        return self._scan()

    def flush(self) -> list[Packet]:
        """The stream paused (ARIA's 100 ms gap): give up on partial frames.

        Each partial frame loses its ``FA`` and the rest is hunted again, so a
        complete packet behind a truncated one is still delivered. The buffer
        is empty afterwards.
        """
        out = []
        while self.buffer:
            del self.buffer[0]
            self.junk_bytes += 1
            self.abandoned += 1
            out.extend(self._scan())
        return out

    def reset(self) -> None:
        """Drop buffered bytes (counted as junk), keep the counters."""
        self.junk_bytes += len(self.buffer)
        self.buffer.clear()

    def _scan(self) -> list[Packet]:
        buf = self.buffer
        out = []
        pos = 0
        try:
            while True:
                start = buf.find(b"\xfa\xfb", pos)
                if start < 0:
                    # keep a trailing FA: its FB may be in the next chunk
                    stop = len(buf)
                    if stop > pos and buf[-1] == _SYNC0:
                        stop -= 1
                    self.junk_bytes += stop - pos
                    pos = stop
                    return out
                self.junk_bytes += start - pos
                pos = start
                if len(buf) < pos + 3:
                    return out  # wait for COUNT
                count = buf[pos + 2]
                if count < MIN_COUNT or count > self.max_count:
                    self.bad_counts += 1
                    self.junk_bytes += 1
                    pos += 1
                    continue
                end = pos + 3 + count
                if len(buf) < end:
                    return out  # wait for the rest of the frame
                payload = bytes(buf[pos + 3 : end - 2])
                if checksum(payload) != (buf[end - 2] << 8) | buf[end - 1]:
                    self.bad_checksums += 1
                    self.junk_bytes += 1
                    pos += 1
                    continue
                packet = Packet(payload[0], payload[1:])
                self.packets += 1
                pos = end
                out.append(packet)
                if self.on_packet is not None:
                    self.on_packet(packet)
        finally:
            del buf[:pos]
