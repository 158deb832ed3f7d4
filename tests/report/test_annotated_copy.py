"""The annotated MCAP as a copy: an intact input's records byte for byte with the analysis appended, and a
damaged or unindexed input re-packed from what is readable; every output read by the mcap library's indexed
and sequential readers and by Foxglove's TypeScript reader, with indexes that match the data."""

import hashlib
import json
import struct

import pytest
from mcap.reader import make_reader
from mcap.records import Message
from mcap.stream_reader import StreamReader

from dpfdi_batch.runner import analyze_file

from ..conftest import flip_middle_chunk, node_read, rewrite_log, sample_path

NEW = ("/dpfdi/residual", "/dpfdi/prediction", "/dpfdi/window", "/dpfdi/mode_residual", "/dpfdi/episodes")


def _indexed(path):
    """Every message through the summary's chunk indexes: (topic, log_time, publish_time, sequence, data)."""
    with open(path, "rb") as fh:
        reader = make_reader(fh, validate_crcs=True)
        return [(ch.topic, m.log_time, m.publish_time, m.sequence, bytes(m.data))
                for _s, ch, m in reader.iter_messages()]


def _sequential(path):
    """Every message met walking the file's records from the start, with chunk CRCs checked."""
    with open(path, "rb") as fh:
        return sum(isinstance(r, Message) for r in StreamReader(fh, validate_crcs=True).records)


def _data_end(path) -> int:
    """Where the Data End record starts: the footer's summary start minus that record's 13 bytes."""
    data = path.read_bytes()
    _op, _len, summary_start = struct.unpack_from("<BQQ", data, len(data) - 8 - 29)
    return summary_start - 13


def _input_sha(path) -> str:
    with open(path, "rb") as fh:
        return {m.name: m.metadata for m in make_reader(fh).iter_metadata()}["dpfdi.analysis"]["input_sha256"]


def _check_readers_agree(path, node_reader):
    """The three readers see the same messages, and the summary's statistics count exactly those."""
    msgs = _indexed(path)
    with open(path, "rb") as fh:
        summary = make_reader(fh).get_summary()
    stats = summary.statistics
    assert stats.message_count == len(msgs) == _sequential(path)
    by_topic = {}
    for m in msgs:
        by_topic[m[0]] = by_topic.get(m[0], 0) + 1
    assert {summary.channels[c].topic: n for c, n in stats.channel_message_counts.items() if n} == by_topic
    run = node_read(node_reader, path)
    assert run.returncode == 0, run.stderr
    doc = json.loads(run.stdout)
    assert {t: v["count"] for t, v in doc["topics"].items() if v["count"]} == by_topic
    assert doc["messageCount"] == len(msgs)
    return msgs, summary


@pytest.fixture(scope="module")
def intact(tmp_path_factory):
    out = tmp_path_factory.mktemp("copy")
    src = sample_path("bow_two_episodes")
    before = hashlib.sha256(src.read_bytes()).hexdigest()
    result = analyze_file(src, out, report=False)
    assert hashlib.sha256(src.read_bytes()).hexdigest() == before  # the input is never modified
    return src, out / "bow_two_episodes.annotated.mcap", result.summary


def test_an_intact_input_is_copied_byte_for_byte_up_to_its_data_end(intact):
    src, out, summary = intact
    assert not any("annotated MCAP" in w for w in summary["warnings"])
    end = _data_end(src)
    assert out.read_bytes()[:end] == src.read_bytes()[:end]
    with open(out, "rb") as fh:
        chunks = make_reader(fh).get_summary().chunk_indexes
    with open(src, "rb") as fh:
        old = make_reader(fh).get_summary().chunk_indexes
    assert [c.chunk_start_offset for c in chunks[: len(old)]] == [c.chunk_start_offset for c in old]
    assert all(c.chunk_start_offset > end for c in chunks[len(old):]) and len(chunks) > len(old)


def test_every_input_message_is_kept_and_the_analysis_is_found_by_topic(intact, node_reader):
    src, out, summary = intact
    msgs, s = _check_readers_agree(out, node_reader)
    original = _indexed(src)
    assert [m for m in msgs if not m[0].startswith("/dpfdi/")] == original  # bytes, times, order, sequence
    assert set(NEW) <= {c.topic for c in s.channels.values()}
    with open(out, "rb") as fh:
        episodes = [json.loads(m.data) for _s, _c, m in make_reader(fh).iter_messages(topics=["/dpfdi/episodes"])]
    assert [e["level"] for e in episodes] == [4, 2, 4] and len(summary["episodes"]) == 2
    with open(out, "rb") as fh:
        reader = make_reader(fh)
        res = [json.loads(m.data) for _s, _c, m in reader.iter_messages(topics=["/dpfdi/residual"])]
        atts = {a.name: a.data for a in reader.iter_attachments()}
    assert len(res) > 1000 and all(r["ratio"] == pytest.approx(r["r_m"] / r["limit_m"], abs=2e-3) for r in res)
    assert atts["bow_two_episodes.summary.json"] == (out.parent / "bow_two_episodes.summary.json").read_bytes()
    assert "vessel.toml" in atts  # the input's attachment is still there
    assert _input_sha(out) == hashlib.sha256(src.read_bytes()).hexdigest()  # hashed while it was read


def test_the_analysis_written_a_block_at_a_time_is_the_same_messages(intact, tmp_path, monkeypatch, node_reader):
    """A long log's /dpfdi/ messages are formatted and packed a block at a time (MESSAGES_PER_CALL); in blocks of
    997 the sample's 12 000 come out as in one: the same topics, times, sequence numbers and bytes, in order, and
    every reader agrees with the indexes."""
    from dpfdi_batch.report import annotated

    monkeypatch.setattr(annotated, "MESSAGES_PER_CALL", 997)
    src, whole, _ = intact
    analyze_file(src, tmp_path, report=False)
    blocks = tmp_path / "bow_two_episodes.annotated.mcap"
    msgs, _ = _check_readers_agree(blocks, node_reader)
    new = [m for m in msgs if m[0].startswith("/dpfdi/")]
    assert len(new) > 10 * 997 and new == [m for m in _indexed(whole) if m[0].startswith("/dpfdi/")]
    with open(blocks, "rb") as fh:
        assert len(make_reader(fh).get_summary().chunk_indexes) > len(new) // 997


def test_a_damaged_input_is_repacked_from_its_readable_chunks(tmp_path, node_reader):
    many = rewrite_log(sample_path("bow1_total"), tmp_path / "many.mcap", chunk_size=64 * 1024)
    bad = tmp_path / "damaged.mcap"
    victim = flip_middle_chunk(many, bad)
    out = tmp_path / "out"
    summary = analyze_file(bad, out, report=False).summary
    assert summary["status"] == "degraded"
    assert any("annotated MCAP: the reader found the input damaged" in w and "re-packed" in w
               for w in summary["warnings"])
    msgs, _s = _check_readers_agree(out / "damaged.annotated.mcap", node_reader)
    kept = {m for m in msgs if not m[0].startswith("/dpfdi/")}
    full = _indexed(many)
    outside = [m for m in full if not victim.message_start_time <= m[1] <= victim.message_end_time]
    assert set(outside) <= kept  # the chunks before and after the damaged one, byte for byte
    assert len(kept) < len(full)  # and the damaged chunk's messages are not invented
    assert any(m[0] == "/dpfdi/residual" for m in msgs)
    assert _input_sha(out / "damaged.annotated.mcap") == hashlib.sha256(bad.read_bytes()).hexdigest()


def test_an_input_without_chunks_is_repacked_whole(tmp_path, node_reader):
    flat = rewrite_log(sample_path("stern1_total"), tmp_path / "flat.mcap", chunked=False)
    summary = analyze_file(flat, tmp_path / "out", report=False).summary
    assert any("not chunked and indexed" in w for w in summary["warnings"])
    msgs, _s = _check_readers_agree(tmp_path / "out" / "flat.annotated.mcap", node_reader)
    assert sorted(m for m in msgs if not m[0].startswith("/dpfdi/")) == sorted(_indexed(flat))
