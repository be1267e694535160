"""Logs that prove their integrity (issue 30, item 4): one flipped bit in any chunk or
attachment of a real log is damage, reported with the chunk's time range by every tool
that reads logs (inspect, export, report, replay, compare), each exiting 2 with one line;
a log cut short is TRUNCATED, not damaged; an undamaged log reads as the mcap package's
own reader reads it. Where the records are and their time ranges come from mcap's reader
(the oracle), not from the reader under test."""
import io
import json
import random
import struct
import subprocess
import sys
from pathlib import Path

import pytest
import zstandard
from mcap.reader import make_reader

from orchestrator.cdr import Layout
from orchestrator.mcap_log import DamagedLog, read_log
from orchestrator.mcap_reader import McapScan
from orchestrator.mcap_writer import Writer
from shoulder.cli import main
from tests.master_fixtures import build_test_fmus, two_mass_scenario
from tests.test_mcap_writer import random_calls, written

REPOSITORY = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def log(tmp_path_factory):
    """1.2 s of the two-mass oscillator at 0.5 ms: three chunks or more, four attachments."""
    folder = tmp_path_factory.mktemp("integrity")
    scenario = two_mass_scenario(folder, build_test_fmus(folder / "fmus"), "step: 0.0005",
                                 stop=1.2)
    result = subprocess.run([sys.executable, "-m", "shoulder.cli", "run", str(scenario),
                             "--quiet"], capture_output=True, text=True, cwd=REPOSITORY)
    assert result.returncode == 0, result.stderr
    return folder / "two_mass.mcap"


def summary(path):
    return make_reader(open(path, "rb")).get_summary()


def chunks(path):
    """(offset, length, 'chunk at byte N (t = a-b s)') of every chunk, from mcap's index."""
    return [(c.chunk_start_offset, c.chunk_length,
             f"chunk at byte {c.chunk_start_offset} (t = {c.message_start_time / 1e9:.6g}-"
             f"{c.message_end_time / 1e9:.6g} s)") for c in summary(path).chunk_indexes]


def attachments(path):
    return [(a.offset, a.length, f"attachment {a.name!r} at byte {a.offset}")
            for a in summary(path).attachment_indexes]


def flipped(path, folder, offset, length, seed):
    """A copy of the log with one bit flipped at a seeded random place of the record
    [offset, offset + length)."""
    data = bytearray(path.read_bytes())
    bit = random.Random(seed).randrange(length * 8)
    data[offset + bit // 8] ^= 1 << (bit % 8)
    copy = folder / f"flipped_{offset}_{seed}.mcap"
    copy.write_bytes(data)
    return copy


def test_an_undamaged_log_reads_as_mcaps_reader_reads_it(log):
    contents = read_log(log)
    assert contents.state() == "complete, run finished (0-1.2 s)"
    reader = make_reader(open(log, "rb"))
    expected = {}
    for _, channel, message in reader.iter_messages(log_time_order=False):
        if channel.message_encoding == "cdr":
            payload = Layout(json.loads(channel.metadata["types"])
                             if "types" in channel.metadata else
                             ["Real"] * len(json.loads(channel.metadata["variables"])))\
                .decode(message.data)
        elif channel.message_encoding == "json":
            payload = json.loads(message.data)
        else:
            continue                                        # protobuf: /log, checked below
        expected.setdefault(channel.topic, []).append((message.log_time, payload))
    assert {topic: contents.messages[topic] for topic in expected} == expected
    assert len(contents.messages["/m1/outputs"]) == 2401
    assert len(contents.messages["/log"]) == 2
    assert contents.attachments == {a.name: a.data for a in reader.iter_attachments()}
    assert contents.metadata == {m.name: m.metadata for m in reader.iter_metadata()}


def test_one_flipped_bit_in_any_chunk_or_attachment_is_damage_with_its_time_range(
        log, tmp_path):
    """Five seeded bits in each of the three or more chunks (header fields, lengths, CRC,
    compressed data alike) and in each of the four attachments."""
    records = chunks(log) + attachments(log)
    assert len(chunks(log)) >= 3 and len(attachments(log)) == 4
    original = log.read_bytes()
    for offset, length, where in records:
        for seed in range(5):
            copy = flipped(log, tmp_path, offset, length, seed)
            with pytest.raises(DamagedLog) as raised:
                read_log(copy)
            expected = [where]
            if where.startswith("chunk") and chunk_records(copy.read_bytes(), offset) == \
                    chunk_records(original, offset):
                expected.append("data section")    # a bit zstd ignores: records intact
            assert any(text in str(raised.value) for text in expected), (seed, str(raised.value))
            assert "\n" not in str(raised.value)


def chunk_records(data: bytes, offset: int) -> bytes:
    """The decompressed records of the chunk record at `offset` (MCAP: opcode, length, start
    and end time, uncompressed size, CRC, compression string, records), by zstandard."""
    position = offset + 1 + 8 + 8 + 8 + 8 + 4
    name_length, = struct.unpack_from("<I", data, position)
    compression = data[position + 4:position + 4 + name_length].decode(errors="replace")
    position += 4 + name_length
    size, = struct.unpack_from("<Q", data, position)
    raw = bytes(data[position + 8:position + 8 + size])
    if compression != "zstd":
        return raw
    try:
        return zstandard.ZstdDecompressor().decompressobj().decompress(raw)
    except zstandard.ZstdError:
        return b""


def test_the_header_metadata_and_message_indexes_are_checked_too(log, tmp_path):
    """What no chunk or attachment CRC covers, the data section's CRC does (DataEnd); the
    summary has its own CRC (the footer); the footer and magic a flipped bit away from
    what they must be."""
    data = log.read_bytes()
    index = summary(log)
    first_chunk = index.chunk_indexes[0]
    message_index = min(first_chunk.message_index_offsets.values())
    metadata = index.metadata_indexes[-1]
    summary_start = struct.unpack_from("<Q", data, len(data) - 8 - 29 + 9)[0]
    places = {"header": (8, 20), "message index": (message_index, 20),
              "metadata": (metadata.offset, metadata.length),
              "summary": (summary_start, len(data) - 8 - 29 - summary_start),
              "footer": (len(data) - 8 - 29, 29 + 8)}
    for name, (offset, length) in places.items():
        for seed in range(3):
            with pytest.raises(DamagedLog, match="DAMAGED"):
                read_log(flipped(log, tmp_path, offset, length, seed))


def test_a_cut_log_is_truncated_and_a_damaged_cut_log_is_damaged(log, tmp_path):
    """Cut inside each chunk, or a byte before the end: TRUNCATED, readable up to the
    chunk before; the same cut with a bit flipped in an earlier chunk: that damage."""
    data = log.read_bytes()
    found = chunks(log)
    for k, (offset, length, _) in enumerate(found):
        cut = tmp_path / f"cut_{k}.mcap"
        cut.write_bytes(data[:offset + length // 2])
        contents = read_log(cut)
        assert contents.truncated and contents.state().startswith("TRUNCATED")
        readable = contents.time_range()
        before = summary(log).chunk_indexes[k - 1].message_end_time / 1e9 if k else None
        assert (readable is None) if k == 0 else readable[1] == pytest.approx(before)
    (tmp_path / "end.mcap").write_bytes(data[:-1])
    assert read_log(tmp_path / "end.mcap").truncated
    offset, length, where = found[0]
    damaged = bytearray(data[:found[-1][0] + found[-1][1] // 2])
    damaged[offset + length - 100] ^= 0x10                  # compressed data, first chunk
    (tmp_path / "damaged_cut.mcap").write_bytes(damaged)
    with pytest.raises(DamagedLog) as raised:
        read_log(tmp_path / "damaged_cut.mcap")
    assert where in str(raised.value)


@pytest.mark.parametrize("tool", ["inspect", "export", "report", "replay", "compare"])
def test_every_tool_refuses_a_damaged_log_with_one_line_naming_the_damage(
        tool, log, tmp_path, capsys):
    """One bit in each chunk and each attachment, one damaged log each: exit 2, one line
    on stderr naming the damaged record and its time range, nothing written."""
    for offset, length, where in chunks(log) + attachments(log):
        damaged = flipped(log, tmp_path, offset, length, seed=7)
        out = tmp_path / "out"
        arguments = {"inspect": ["inspect", damaged],
                     "export": ["export", damaged, "--csv", out],
                     "report": ["report", damaged],
                     "replay": ["replay", damaged, "--component", "m2"],
                     "compare": ["compare", log, damaged, "-o", out]}[tool]
        assert main([str(a) for a in arguments]) == 2
        captured = capsys.readouterr()
        lines = captured.err.strip().splitlines()
        assert len(lines) == 1 and f"{damaged}: DAMAGED: " in lines[0] and where in lines[0]
        assert not out.exists()
        assert not list(tmp_path.glob("*_report")) and not list(tmp_path.glob("*.png"))


def test_the_command_says_so_in_a_real_process_without_a_traceback(log, tmp_path):
    offset, length, where = chunks(log)[1]
    damaged = flipped(log, tmp_path, offset, length, seed=3)
    result = subprocess.run([sys.executable, "-m", "shoulder.cli", "inspect", str(damaged)],
                            capture_output=True, text=True, cwd=REPOSITORY)
    assert result.returncode == 2 and result.stdout == ""
    assert result.stderr.count("\n") == 1 and where in result.stderr
    assert "Traceback" not in result.stderr


@pytest.mark.parametrize("seed, chunk_size, compressed", [(1, 1000, True), (2, 1000, False),
                                                          (5, 1, True)])
def test_another_writers_file_reads_as_mcap_reads_it_and_its_damage_is_found(
        seed, chunk_size, compressed):
    """The writer tests' random calls (another library's name: the spec's tolerance, not
    this project's rules): every record mcap's reader finds, and a flipped bit in any
    chunk or attachment found by its CRC."""
    data = written(Writer, random_calls(seed, 300, 4), chunk_size, "zstd" if compressed else "")
    scan = McapScan(data)
    messages = [(r.channel_id, r.log_time, r.data) for r in scan.records()
                if type(r).__name__ == "Message"]
    assert not scan.damage and not scan.truncated
    reader = make_reader(io.BytesIO(data))
    assert messages == [(m.channel_id, m.log_time, m.data)
                        for _, _, m in reader.iter_messages(log_time_order=False)]
    index = reader.get_summary()
    rng = random.Random(seed)
    for record in index.chunk_indexes[:20] + index.attachment_indexes:
        offset = getattr(record, "chunk_start_offset", getattr(record, "offset", None))
        length = getattr(record, "chunk_length", getattr(record, "length", None))
        damaged = bytearray(data)
        bit = rng.randrange(length * 8)
        damaged[offset + bit // 8] ^= 1 << (bit % 8)
        scan = McapScan(bytes(damaged))
        list(scan.records())
        assert any(d.offset == offset for d in scan.damage), (offset, bit, scan.damage)

