"""Reading MCAP logs, including every kind of damage a logger produces."""

import struct

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from mcap.writer import CompressionType, Writer

from dpfdi_batch.errors import LogReadError
from dpfdi_batch.logio import read_log
from dpfdi_batch.resources import schema_text

from ..conftest import ROOT, flip_middle_chunk, make_log, rewrite_log, sample_path


@pytest.fixture(scope="module")
def small_log(tmp_path_factory):
    return make_log(tmp_path_factory.mktemp("logs") / "small.mcap", scenario={"duration_s": 120.0})


def test_reads_every_topic_of_a_sample(vessel):
    raw = read_log(sample_path("bow1_total"))
    assert raw.complete and not raw.warnings
    pose = raw.topics["/vessel/pose"]
    assert pose.schema_name == "dpfdi.VesselPose"
    assert pose.frame.columns == ["x", "y", "psi"]
    assert 9.0 < pose.count / 2700 < 11.0  # 10 Hz plus the odd duplicate
    assert raw.topics["/thrusters/command"].frame["thrust"].list.len().unique().to_list() == [6]
    assert "dpfdi.scenario" in raw.metadata and "vessel.toml" in raw.attachments


def test_not_an_mcap_file(tmp_path):
    p = tmp_path / "notes.mcap"
    p.write_text("hello, this is not a log\n")
    with pytest.raises(LogReadError, match=r"notes\.mcap: not an MCAP file"):
        read_log(p)


def test_empty_file(tmp_path):
    p = tmp_path / "empty.mcap"
    p.write_bytes(b"")
    with pytest.raises(LogReadError, match=r"empty\.mcap: empty file"):
        read_log(p)


def test_missing_file(tmp_path):
    with pytest.raises(LogReadError, match="cannot open"):
        read_log(tmp_path / "nowhere.mcap")


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(fraction=st.floats(min_value=0.0, max_value=1.0))
def test_truncated_anywhere_gives_a_clear_error_or_the_readable_prefix(small_log, tmp_path_factory, fraction):
    data = small_log.read_bytes()
    cut = int(fraction * (len(data) - 1))
    p = tmp_path_factory.mktemp("cut") / "cut.mcap"
    p.write_bytes(data[:cut])
    try:
        raw = read_log(p)
    except LogReadError as err:
        assert "cut.mcap" in str(err)
        return
    full = read_log(small_log)
    if cut < len(data):
        assert raw.warnings, "a truncated file must say so"
    for topic, td in raw.topics.items():
        ref = full.topics[topic]
        assert td.count <= ref.count
        np.testing.assert_array_equal(td.log_time_ns, ref.log_time_ns[: td.count])  # a prefix, in order


def test_flipped_bytes_in_a_chunk_skip_that_chunk_with_a_warning(small_log, tmp_path):
    """A log of many chunks with one damaged in the middle: that chunk is skipped with a warning, and the chunks
    before and after it are read whole."""
    many = rewrite_log(small_log, tmp_path / "many.mcap")
    p = tmp_path / "flipped.mcap"
    victim = flip_middle_chunk(many, p)
    raw = read_log(p)
    assert any("damaged chunk" in w for w in raw.warnings)
    full = read_log(many)
    for topic, td in full.topics.items():
        got = raw.topics[topic].log_time_ns
        before = td.log_time_ns[td.log_time_ns < victim.message_start_time]
        after = td.log_time_ns[td.log_time_ns > victim.message_end_time]
        assert np.isin(before, got).all() and np.isin(after, got).all(), topic  # its neighbours read whole
        assert len(got) < len(td.log_time_ns) or not ((td.log_time_ns >= victim.message_start_time)
                                                      & (td.log_time_ns <= victim.message_end_time)).any()


def _write_raw(path, messages, schema="dpfdi.VesselPose", topic="/vessel/pose"):
    """Write messages (log_time_ns, payload) in the given file order, uncompressed chunks."""
    with open(path, "wb") as fh:
        w = Writer(fh, compression=CompressionType.NONE)
        w.start()
        sid = w.register_schema(schema, "jsonschema", schema_text(schema).encode())
        cid = w.register_channel(topic, "json", sid)
        for t, data in messages:
            w.add_message(cid, log_time=t, data=data, publish_time=t)
        w.finish()


def test_invalid_json_names_the_topic(tmp_path):
    p = tmp_path / "badjson.mcap"
    _write_raw(p, [(1, b'{"x": 1, "y": 2, "psi": 0}'), (2, b'{"x": 1, "y": ')])
    with pytest.raises(LogReadError, match=r"badjson\.mcap: no readable messages \(topic /vessel/pose could not be "
                                           r"decoded and was left out: message 1 .* not valid JSON"):
        read_log(p)


def test_a_channel_declared_again_as_another_topic_is_named():
    from pathlib import Path

    from mcap.records import Channel

    from dpfdi_batch.logio.reader import _Collector

    col = _Collector(Path("x.mcap"), None)
    col.channel(Channel(id=1, topic="/vessel/velocity", message_encoding="json", schema_id=1, metadata={}))
    col.channel(Channel(id=1, topic="/vessel/velocity", message_encoding="json", schema_id=1, metadata={}))
    assert col.warnings == []  # the summary section repeats each declaration: no warning
    col.channel(Channel(id=1, topic="/environment/wind", message_encoding="json", schema_id=2, metadata={}))
    assert col.channels[1].topic == "/vessel/velocity"
    assert "channel 1 is declared again as topic /environment/wind" in col.warnings[0]


def test_a_field_whose_messages_disagree_on_its_shape_is_left_out_and_named(small_log, tmp_path, vessel):
    """A logger's status field that is a table in one pose message, a list in the next and text in a third: the
    pose keeps its other fields and the analysis runs; inspect names the field left out and why, and a mapping
    that needs it is told so."""
    import json

    from mcap.reader import make_reader

    from dpfdi_batch.errors import DpfdiError
    from dpfdi_batch.inspection import describe
    from dpfdi_batch.runner import load_voyage

    shapes = [{"code": 1}, [1, 2], "ok"]
    log = tmp_path / "mixed.mcap"
    with open(small_log, "rb") as fh, open(log, "wb") as oh:
        reader, w = make_reader(fh), Writer(oh)
        w.start()
        summary = reader.get_summary()
        sids = {i: w.register_schema(x.name, x.encoding, x.data) for i, x in summary.schemas.items()}
        cids = {i: w.register_channel(c.topic, c.message_encoding, sids[c.schema_id])
                for i, c in summary.channels.items()}
        k = 0
        for _s, ch, m in reader.iter_messages():
            data = m.data
            if ch.topic == "/vessel/pose":
                data = json.dumps({**json.loads(data), "status": shapes[k % 3]}).encode()
                k += 1
            w.add_message(cids[ch.id], m.log_time, data, m.publish_time, m.sequence)
        for a in reader.iter_attachments():
            w.add_attachment(a.create_time, a.log_time, a.name, a.media_type, a.data)
        w.finish()
    pose = read_log(log).topics["/vessel/pose"]
    assert pose.frame.columns == ["x", "y", "psi"] and "different shapes" in pose.left_out["status"]
    assert "left out: status: it holds values of different shapes" in describe(log, None, None)
    voyage = load_voyage(log)[0]  # the pose without its status is all the analysis reads
    assert voyage.valid.mean() > 0.9
    mapping = tmp_path / "status.toml"
    mapping.write_text((ROOT / "pipelines" / "osc.toml").read_text().replace('field = "psi"', 'field = "status"'))
    with pytest.raises(DpfdiError, match=r"has no field 'status' \(field 'status' was left out: it holds values"):
        load_voyage(log, None, mapping)


def _same_topics(a, b) -> None:
    assert a.topics.keys() == b.topics.keys()
    for name, t in a.topics.items():
        assert np.array_equal(t.log_time_ns, b.topics[name].log_time_ns), name
        assert t.frame.equals(b.topics[name].frame), name


def _message_index_at(path) -> int:
    """Byte position of the first message index record of a file (its opcode)."""
    data = path.read_bytes()
    off = 8
    while off < len(data):
        op, length = struct.unpack_from("<BQ", data, off)
        if op == 0x07:
            return off
        off += 9 + length
    raise AssertionError("no message index")


def test_chunks_are_read_at_their_message_index_offsets_and_a_wrong_index_falls_back_to_the_walk(tmp_path,
                                                                                                 monkeypatch):
    """Issue 39: every chunk of a sample is read from its message indexes, and the topics are those of the
    record-by-record walk exactly; a message index whose offset points into a payload is not trusted: that chunk is
    walked, with the same result and no warning."""
    import dpfdi_batch.logio.reader as reader

    path = sample_path("bow1_total")
    used = []
    real = reader._Collector.indexed_chunk
    monkeypatch.setattr(reader._Collector, "indexed_chunk", lambda self, d, ix: used.append(real(self, d, ix)) or
                        used[-1])
    indexed = read_log(path)
    assert used and all(used)
    monkeypatch.setattr(reader._Collector, "indexed_chunk", lambda self, d, ix: False)
    walked = read_log(path)
    _same_topics(indexed, walked)
    assert indexed.warnings == walked.warnings and indexed.intact

    bad = tmp_path / "bad_index.mcap"
    data = bytearray(path.read_bytes())
    at = _message_index_at(path) + 9 + 6 + 8  # the first entry's offset, after channel, length and its log time
    data[at: at + 8] = struct.pack("<Q", struct.unpack_from("<Q", data, at)[0] + 3)
    bad.write_bytes(bytes(data))
    used.clear()
    monkeypatch.setattr(reader._Collector, "indexed_chunk", lambda self, d, ix: used.append(real(self, d, ix)) or
                        used[-1])
    damaged = read_log(bad)
    assert used.count(False) == 1 and used.count(True) == len(used) - 1
    _same_topics(damaged, walked)
    assert damaged.warnings == walked.warnings
