"""The streaming receiver: junk, bad frames, split chunks, fuzzing."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sonargrid_cli import arcos
from sonargrid_cli.arcos import Packet, PacketReceiver
from sonargrid_cli.arcos.packet import checksum, frame, parse_frame

STOP = bytes.fromhex("FAFB031D001D")
VEL = bytes.fromhex("FAFB060B3B64006F3B")


def naive_parse(stream: bytes, max_count: int = 255):
    """Reference: the same hunt over the whole stream at once.

    Returns [(start, end, Packet)]; an incomplete frame at the end is skipped
    like a bad one (what :meth:`PacketReceiver.flush` does).
    """
    out, i = [], 0
    while i < len(stream):
        if stream[i : i + 2] != b"\xfa\xfb" or i + 3 > len(stream):
            i += 1
            continue
        count = stream[i + 2]
        end = i + 3 + count
        if not 3 <= count <= max_count or end > len(stream):
            i += 1
            continue
        payload = stream[i + 3 : end - 2]
        if checksum(payload) != (stream[end - 2] << 8) | stream[end - 1]:
            i += 1
            continue
        out.append((i, end, Packet(payload[0], payload[1:])))
        i = end
    return out


def feed(rx: PacketReceiver, stream: bytes, cuts=()):
    got, last = [], 0
    for cut in sorted(set(cuts)) + [len(stream)]:
        got += rx.data_received(stream[last:cut])
        last = cut
    got += rx.flush()
    return got


def test_junk_before_the_first_packet():
    rx = PacketReceiver()
    got = rx.data_received(b"WMS2\r" + STOP + VEL)
    assert got == [Packet(0x1D), Packet(0x0B, bytes([0x3B, 0x64, 0x00]))]
    assert rx.packets == 2 and rx.junk_bytes == 5 and rx.bad_checksums == 0 and rx.pending == 0


def test_every_split_point_of_a_packet():
    for cut in range(len(VEL) + 1):
        rx = PacketReceiver()
        got = rx.data_received(VEL[:cut])
        got += rx.data_received(VEL[cut:])
        assert got == [parse_frame(VEL)], cut


def test_byte_by_byte():
    rx = PacketReceiver()
    got = []
    for b in b"\x00\xfa" + STOP + b"\xfa\xfa" + VEL:
        got += rx.data_received(bytes([b]))
    # "FA FA FA FB": the FAs before the header are junk
    assert got == [parse_frame(STOP), parse_frame(VEL)]
    assert rx.junk_bytes == 4


def test_stray_header_before_a_packet_needs_the_gap_timeout():
    # "FA FB" then VEL: the stray header's COUNT is VEL's FA (250), so the
    # receiver waits for 250 bytes, as ARIA would until its 100 ms gap limit
    rx = PacketReceiver()
    assert rx.data_received(b"\xfa\xfb" + VEL) == []
    assert rx.flush() == [parse_frame(VEL)]


def test_bad_checksum_is_dropped_and_counted():
    bad = bytearray(VEL)
    bad[-1] ^= 0x01
    rx = PacketReceiver()
    assert rx.data_received(bytes(bad) + STOP) == [parse_frame(STOP)]
    assert rx.bad_checksums == 1 and rx.packets == 1
    assert rx.junk_bytes == len(bad)


def test_real_packet_inside_a_bad_frame_is_found():
    # a header claiming 20 bytes swallows STOP; its checksum fails, the hunt
    # resumes right after its FA and STOP is found
    junk = b"\xfa\xfb\x14\x01\x02"
    stream = junk + STOP + bytes(20)
    rx = PacketReceiver()
    assert rx.data_received(stream) == [parse_frame(STOP)]
    assert rx.bad_checksums == 1


def test_truncated_packet_then_a_real_one():
    # VEL cut after 5 bytes: its COUNT (6) reaches into STOP, the checksum
    # fails, the hunt resumes after its FA and finds STOP
    rx = PacketReceiver()
    assert rx.data_received(VEL[:5] + STOP) == [parse_frame(STOP)]
    assert rx.bad_checksums == 1 and rx.junk_bytes == 5


def test_flush_gives_up_a_partial_frame_and_recovers_what_follows():
    long_claim = b"\xfa\xfb\xf0" + STOP  # claims 240 bytes, only 6 arrived
    rx = PacketReceiver()
    assert rx.data_received(long_claim) == []
    assert rx.pending == len(long_claim)
    assert rx.flush() == [parse_frame(STOP)]
    assert rx.abandoned == 1 and rx.pending == 0
    assert rx.junk_bytes + len(STOP) == len(long_claim)


@pytest.mark.parametrize("count", [0, 1, 2])
def test_count_below_3_is_junk(count):
    rx = PacketReceiver()
    got = rx.data_received(b"\xfa\xfb" + bytes([count]) + STOP)
    assert got == [parse_frame(STOP)]
    assert rx.bad_counts == 1


def test_max_count_200_byte_packets():
    rx = PacketReceiver(max_count=197)
    big = frame(0x20, bytes(194))  # 200 bytes, COUNT 197: accepted
    bigger = frame(0x20, bytes(195), limit=258)  # COUNT 198: rejected
    assert rx.data_received(big) == [parse_frame(big)]
    assert rx.data_received(bigger + STOP) == [parse_frame(STOP)]
    assert rx.bad_counts == 1
    # ARIA's limit (255) takes it
    rx255 = PacketReceiver()
    longest = frame(0x20, bytes(252), limit=258)
    assert rx255.data_received(longest) == [parse_frame(longest)]
    with pytest.raises(ValueError):
        PacketReceiver(max_count=256)


def test_callback_and_reset():
    seen = []
    rx = PacketReceiver(on_packet=seen.append)
    rx.data_received(STOP + VEL[:4])
    assert seen == [parse_frame(STOP)] and rx.pending == 4
    rx.reset()
    assert rx.pending == 0 and rx.junk_bytes == 4


def test_sip_stream_at_9600_baud_chunks():
    sip = bytes.fromhex(
        "fa fb 2c 32 64 00 ce ff 00 04 c8 00 c8 00 82 00 00 00 00 1f 00 00 02 00 dc 05"
        " 01 88 13 00 00 00 00 00 82 00 00 00 00 00 00 00 00 81 00 66 b8"
    )
    stream = b"WMS2\r" + (sip + b"\x00") * 5
    rx = PacketReceiver()
    got = feed(rx, stream, cuts=range(0, len(stream), 7))
    assert [arcos.decode_sip(p).y_signed for p in got] == [-50] * 5
    assert rx.junk_bytes == 5 + 5


# --- fuzzing ------------------------------------------------------------------------

frames = st.builds(
    lambda pid, data: frame(pid, data), st.integers(0, 255), st.binary(max_size=40)
)


@st.composite
def junk(draw):
    kind = draw(st.sampled_from(["random", "no_fa", "wms", "truncated", "corrupt", "header"]))
    if kind == "random":
        return draw(st.binary(max_size=30))
    if kind == "no_fa":
        return bytes(b for b in draw(st.binary(max_size=30)) if b != 0xFA)
    if kind == "wms":
        return b"WMS2\r"
    if kind == "header":
        return b"\xfa\xfb" + bytes([draw(st.integers(0, 255))])
    f = draw(frames)
    if kind == "truncated":
        return f[: draw(st.integers(1, len(f) - 1))]
    raw = bytearray(f)
    raw[draw(st.integers(3, len(raw) - 1))] ^= draw(st.integers(1, 255))
    return bytes(raw)


@st.composite
def streams(draw):
    parts = draw(st.lists(st.tuples(junk(), frames), max_size=8))
    tail = draw(junk())
    stream, spans = b"", []
    for j, f in parts:
        stream += j
        spans.append((len(stream), len(stream) + len(f), parse_frame(f)))
        stream += f
    stream += tail
    cuts = draw(st.lists(st.integers(0, len(stream)), max_size=12))
    return stream, spans, cuts


@settings(max_examples=300, deadline=None)
@given(st.binary(max_size=600), st.lists(st.integers(0, 600), max_size=20))
def test_random_bytes_never_raise_and_only_verified_packets(stream, cuts):
    rx = PacketReceiver()
    got = feed(rx, stream, [c for c in cuts if c <= len(stream)])
    for p in got:
        assert parse_frame(bytes(p)) == p
    assert got == [p for _, _, p in naive_parse(stream)]
    assert rx.pending == 0
    assert rx.junk_bytes + sum(len(bytes(p)) for p in got) == len(stream)
    assert rx.packets == len(got)


@settings(max_examples=300, deadline=None)
@given(streams())
def test_valid_packets_embedded_in_junk_are_recovered(case):
    stream, spans, cuts = case
    rx = PacketReceiver()
    got = feed(rx, stream, cuts)
    found = naive_parse(stream)
    # streaming with any chunking == the whole-stream reference
    assert got == [p for _, _, p in found]
    for p in got:
        assert parse_frame(bytes(p)) == p
    # every real packet is delivered unless a frame made of junk that passed
    # its checksum by chance covers part of it (then no receiver can tell)
    real = {(s, e) for s, e, _ in spans}
    impostors = [(s, e) for s, e, _ in found if (s, e) not in real]
    found_spans = {(s, e) for s, e, _ in found}
    for s, e, _ in spans:
        if (s, e) not in found_spans:
            assert any(a < e and s < b for a, b in impostors), (s, e)
    assert rx.junk_bytes + sum(e - s for s, e, _ in found) == len(stream)


@settings(max_examples=200, deadline=None)
@given(
    st.lists(st.tuples(st.binary(max_size=20).map(lambda b: b.replace(b"\xfa", b"")), frames), max_size=8),
    st.lists(st.integers(0, 2000), max_size=12),
)
def test_junk_without_fa_never_costs_a_packet(parts, cuts):
    stream = b"".join(j + f for j, f in parts)
    rx = PacketReceiver()
    got = feed(rx, stream, [c for c in cuts if c <= len(stream)])
    assert got == [parse_frame(f) for _, f in parts]
    assert rx.bad_checksums == 0 and rx.bad_counts == 0
