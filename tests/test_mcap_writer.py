"""The lean MCAP writer (orchestrator/mcap_writer.py) against its oracle, the mcap package's
Writer: the same calls give the same bytes, on a real run's calls and on edge cases (no
message, one message, chunk boundaries, attachments and metadata between messages, many
channels, times out of order, no compression); a disk that fails mid-run leaves the log
readable up to its last complete chunk, the run failing with one line."""
import errno
import io
import random
import struct
from pathlib import Path

import pytest
from mcap.reader import make_reader
from mcap.writer import CompressionType
from mcap.writer import Writer as McapWriter

from orchestrator import mcap_log
from orchestrator.cdr import HEADER, Layout
from orchestrator.mcap_log import read_log
from orchestrator.mcap_writer import Writer
from orchestrator.run import run

SCENARIO = Path(__file__).resolve().parents[1] / "scenarios" / "abduction_6dof.yaml"


def written(writer_class, calls, chunk_size, compression, **options):
    stream = io.BytesIO()
    writer = writer_class(stream, chunk_size=chunk_size, compression=compression, **options)
    for name, args, *options in calls:
        getattr(writer, name)(*args, **(options[0] if options else {}))
    return stream.getvalue()


def assert_same_file(calls, chunk_size=256 * 1024, compressed=True, data_crc=False):
    """Our bytes are mcap's bytes; mcap's reader finds every message added."""
    ours = written(Writer, calls, chunk_size, "zstd" if compressed else "", data_crc=data_crc)
    theirs = written(McapWriter, calls, chunk_size,
                     CompressionType.ZSTD if compressed else CompressionType.NONE,
                     enable_data_crcs=data_crc)
    assert ours == theirs
    added = [(args[0], args[1], bytes(args[2])) for name, args, *_ in calls
             if name == "add_message"]
    reader = make_reader(io.BytesIO(ours))
    found = [(m.channel_id, m.log_time, m.data)
             for _, _, m in reader.iter_messages(log_time_order=False)]
    assert found == added
    return ours


def random_calls(seed, messages, channels, largest=3000):
    """start, schemas and channels (some registered between messages), messages of
    random channels, sizes (0 to `largest` bytes) and times (zero, repeated, going back),
    attachments and metadata between them, finish."""
    rng = random.Random(seed)
    calls = [("start", ("x-test", "tests/test_mcap_writer"))]
    registered = 0

    def register():
        nonlocal registered
        registered += 1
        calls.append(("register_schema", (f"schema{registered}", "jsonschema",
                                          rng.randbytes(rng.randrange(0, 200)))))
        metadata = {f"key{k}": "välue" * k for k in range(rng.randrange(0, 3))}
        calls.append(("register_channel", (f"/topic/{registered}", "json",
                                           rng.randrange(0, registered + 1), metadata)))
    for _ in range(max(1, channels // 2)):
        register()
    time_ns = 0
    for k in range(messages):
        if registered < channels and rng.random() < 0.05:
            register()
        if rng.random() < 0.01:
            calls.append(("add_attachment", (rng.randrange(1 << 40), rng.randrange(1 << 30),
                                             f"attachment {k} ü.bin", "application/x-test",
                                             rng.randbytes(rng.randrange(0, 500)))))
        if rng.random() < 0.01:
            calls.append(("add_metadata", (f"metadata {k}", {f"k{j}": str(rng.random())
                                                              for j in range(rng.randrange(3))})))
        time_ns = max(0, time_ns + rng.choice((-5, 0, 1, 1000, 1000)))
        calls.append(("add_message", (rng.randrange(1, registered + 1), time_ns,
                                      rng.randbytes(rng.randrange(0, largest)),
                                      time_ns + rng.randrange(3), rng.randrange(1 << 32))))
    calls.append(("finish", ()))
    return calls


def test_a_log_without_messages_is_mcaps_bytes():
    assert_same_file([("start", ("", "")), ("finish", ())])
    # schemas and channels live in a chunk; a chunk without messages is not written
    assert_same_file([("start", ("x-test", "tests")),
                      ("register_schema", ("s", "jsonschema", b"{}")),
                      ("register_channel", ("/a", "json", 1, {"k": "v"})),
                      ("add_attachment", (1, 2, "a", "text/plain", b"")),
                      ("add_metadata", ("m", {})), ("finish", ())])


def test_one_message_is_mcaps_bytes():
    assert_same_file([("start", ("x-test", "tests")),
                      ("register_channel", ("/a", "json", 0)),
                      ("add_message", (1, 7, b'{"a": 1}', 7)), ("finish", ())])


@pytest.mark.parametrize("seed, messages, channels, chunk_size, compressed, data_crc", [
    (1, 400, 4, 1000, True, False),          # a chunk boundary every few messages
    (2, 400, 4, 1000, False, True),
    (3, 2000, 12, 64 * 1024, True, True),    # attachments and metadata inside open chunks
    (4, 600, 300, 4096, True, False),        # channel ids above 255, many message indexes
    (5, 50, 3, 1, True, True),               # one message per chunk
])
def test_random_calls_are_mcaps_bytes(seed, messages, channels, chunk_size, compressed,
                                      data_crc):
    data = assert_same_file(random_calls(seed, messages, channels), chunk_size, compressed,
                            data_crc)
    summary = make_reader(io.BytesIO(data)).get_summary()
    assert len(summary.chunk_indexes) > (1 if chunk_size < 10_000 else 0)


def test_fixed_size_messages_are_the_bytes_of_their_encoded_data():
    """fixed_messages packs the record and the CDR data in one struct: the bytes of
    add_message with the layout's encoding, across chunk boundaries."""
    rng = random.Random(6)
    layout = Layout(["Real", "Integer", "Boolean", "Real", "Enumeration", "Real"])
    wide = Layout(["Real"] * 300)
    ours, theirs = io.BytesIO(), io.BytesIO()
    writers = Writer(ours, chunk_size=5000), McapWriter(theirs, chunk_size=5000)
    for writer in writers:
        writer.start("x-test", "tests")
        schema = writer.register_schema("s", "ros2msg", b"float64 a\n")
        for topic in ("/narrow", "/wide", "/json"):
            writer.register_channel(topic, "cdr", schema)
    narrow = writers[0].fixed_messages(1, layout.data_format, HEADER)
    wide_add = writers[0].fixed_messages(2, wide.data_format, HEADER)
    for k in range(500):
        time_ns = k * 1000 + rng.randrange(-2000, 2000) if k > 2 else k
        row = [rng.uniform(-1e9, 1e9), rng.randrange(-2**31, 2**31), rng.random() < 0.5,
               float("nan") if k % 50 == 0 else -0.0, rng.randrange(5), float("inf")]
        narrow(time_ns, row)
        writers[1].add_message(1, time_ns, layout.encode(row), time_ns)
        if k % 7 == 0:
            values = [rng.gauss(0, 1) for _ in range(300)]
            wide_add(time_ns, values)
            writers[1].add_message(2, time_ns, wide.encode(values), time_ns)
        if k % 11 == 0:
            for writer in writers:
                writer.add_message(3, time_ns, b'{"k": %d}' % k, time_ns)
    for writer in writers:
        writer.add_metadata("summary", {"status": "finished"})
        writer.finish()
    assert ours.getvalue() == theirs.getvalue()


class Recording(Writer):
    """Our writer, every call kept (a fixed-size message as the add_message of its bytes):
    the oracle replays them into mcap's Writer."""
    made = []

    def __init__(self, *args, **options):
        super().__init__(*args, **options)
        self.calls = []
        Recording.made.append(self)

    def record(name):
        def method(self, *args, **options):
            self.calls.append((name, args, options))
            return getattr(Writer, name)(self, *args, **options)
        return method

    start, finish = record("start"), record("finish")
    register_schema, register_channel = record("register_schema"), record("register_channel")
    add_message, add_attachment = record("add_message"), record("add_attachment")
    add_metadata = record("add_metadata")
    del record

    def fixed_messages(self, channel_id, data_format, prefix=b""):
        add, data = super().fixed_messages(channel_id, data_format, prefix), struct.Struct(
            "<" + data_format)

        def recorded(log_time, values):
            self.calls.append(("add_message", (channel_id, log_time,
                                               prefix + data.pack(*values), log_time), {}))
            add(log_time, values)
        return recorded


def test_a_real_runs_log_is_the_file_mcaps_writer_makes_of_the_same_calls(
        built_fmus, tmp_path, monkeypatch):
    """0.3 s of the paper's scenario (scene on): the file on disk, byte for byte."""
    monkeypatch.setattr(mcap_log, "Writer", Recording)
    Recording.made.clear()
    path = tmp_path / "paper.mcap"
    assert run(SCENARIO, ["experiment.stop_time=0.3"], path).summary.status == "finished"
    (writer,) = Recording.made
    names = {name for name, *_ in writer.calls}
    assert {"add_attachment", "add_metadata", "register_channel", "finish"} <= names
    assert sum(name == "add_message" for name, *_ in writer.calls) > 500
    assert written(McapWriter, writer.calls, 256 * 1024, CompressionType.ZSTD,
                   enable_data_crcs=True) == path.read_bytes()


class FullDisk(mcap_log.FlushingFile):
    """A file on a disk with room for `room` bytes: the write that would pass it writes
    what fits, then fails as a full disk does (ENOSPC)."""
    room = 0

    def write(self, data) -> int:
        left = self.room - self.tell()
        if len(data) > left:
            self.file.write(data[:max(left, 0)])
            self.file.flush()
            raise OSError(errno.ENOSPC, "No space left on device")
        return super().write(data)


def test_a_disk_that_fills_mid_run_keeps_the_log_up_to_its_last_chunk(
        built_fmus, tmp_path, monkeypatch):
    overrides = ["experiment.stop_time=2.0"]
    complete = read_log(run(SCENARIO, overrides, tmp_path / "complete.mcap").log_path)
    chunks = make_reader(open(tmp_path / "complete.mcap", "rb")).get_summary().chunk_indexes
    assert len(chunks) >= 3
    FullDisk.room = chunks[1].chunk_start_offset + chunks[1].chunk_length + 100
    monkeypatch.setattr(mcap_log, "FlushingFile", FullDisk)
    result = run(SCENARIO, overrides, tmp_path / "fulldisk.mcap")
    assert result.summary.status == "failed"
    assert result.summary.message == "the log: [Errno 28] No space left on device"
    cut = read_log(tmp_path / "fulldisk.mcap")
    assert cut.truncated and cut.status == "running"
    assert 0 < len(cut.messages["/arm/outputs"]) < len(complete.messages["/arm/outputs"])
    for topic in ("/arm/outputs", "/contact/outputs", "/controller/inputs", "/scene"):
        rows = cut.messages[topic]
        assert rows == complete.messages[topic][:len(rows)]
    times = [t for t, _ in cut.messages["/arm/outputs"]]
    assert times[-1] <= chunks[1].message_end_time


@pytest.mark.parametrize("room", [0, 2000])
def test_a_disk_full_from_the_start_fails_the_run_with_one_line(built_fmus, tmp_path,
                                                                 monkeypatch, room):
    """No room for the header, or for the attachments: the observers cannot start."""
    FullDisk.room = room
    monkeypatch.setattr(mcap_log, "FlushingFile", FullDisk)
    result = run(SCENARIO, ["experiment.stop_time=0.1"], tmp_path / "fulldisk.mcap")
    assert (result.summary.status, result.summary.message) == (
        "failed", "starting the observers: [Errno 28] No space left on device")
    assert (tmp_path / "fulldisk.mcap").stat().st_size == room
