"""Shared fixtures: the shipped sample logs and vessel, and small simulated logs made on the fly."""

from __future__ import annotations

import os
import shutil
import subprocess
import tomllib
from pathlib import Path

import pytest

from dpfdi_batch.model.vessel import load_vessel
from dpfdi_batch.resources import default_vessel_path
from dpfdi_batch.simulator import parse_scenario, resolve_vessel, write_simulated_log
from dpfdi_batch.simulator.samples import SAMPLES

ROOT = Path(__file__).resolve().parent.parent
SAMPLE_DIR = ROOT / "sample_logs"
NODE_DIR = ROOT / "tests" / "node"
# the team's shared folder (contract, checker): beside the clone, or wherever DPFDI_SHARED points
SHARED = Path(os.environ.get("DPFDI_SHARED", ROOT.parent / "shared"))


@pytest.fixture(scope="session")
def vessel():
    return load_vessel(default_vessel_path())


@pytest.fixture(scope="session")
def node_reader():
    if shutil.which("node") is None or shutil.which("npm") is None:
        pytest.fail("Node.js and npm are needed for the independent MCAP check (the machine image has them)")
    if not (NODE_DIR / "node_modules" / "@mcap" / "core").exists():
        subprocess.run(["npm", "ci", "--no-audit", "--no-fund", "--silent"], cwd=NODE_DIR, check=True)
    return NODE_DIR / "read_mcap.mjs"


def node_read(reader: Path, path: Path) -> subprocess.CompletedProcess:
    """Foxglove's TypeScript reader (@mcap/core) on `path`: exit 0 and a JSON description, or exit 1."""
    return subprocess.run(["node", str(reader), str(path)], capture_output=True, text=True, cwd=NODE_DIR)


def sample_path(stem: str) -> Path:
    return SAMPLE_DIR / f"{stem}.mcap"


def scenario_truth(stem: str) -> dict:
    """The failures simulated for a sample log, from its scenario file."""
    sample = next(s for s in SAMPLES if s.stem == stem)
    return tomllib.loads((ROOT / "pipelines" / "scenarios" / f"{sample.scenario}.toml").read_text())


def make_log(path: Path, style: str = "osc", **sections) -> Path:
    """Simulate a short scenario: sections are TOML tables, e.g. scenario={...}, failures=[...]."""
    doc = {"scenario": {"name": path.stem, "duration_s": 600.0, "seed": 3}, "wind": {"speed_mps": 12.0,
                                                                                    "from_deg": 60.0}}
    for k, v in sections.items():
        doc[k] = {**doc.get(k, {}), **v} if isinstance(v, dict) else v
    sc = parse_scenario(doc, path.stem)
    v, text = resolve_vessel(sc.vessel)
    write_simulated_log(sc, "", v, text, path, style)
    return path


def rewrite_log(src: Path, dst: Path, chunk_size: int = 16 * 1024, chunked: bool = True) -> Path:
    """The messages, attachments and metadata of `src` written again by the mcap library, in small chunks (many
    chunks from a short log) or with no chunks at all."""
    from mcap.reader import make_reader
    from mcap.writer import CompressionType, Writer

    with open(src, "rb") as fh, open(dst, "wb") as oh:
        reader = make_reader(fh)
        summary = reader.get_summary()
        w = Writer(oh, chunk_size=chunk_size, compression=CompressionType.ZSTD, use_chunking=chunked)
        w.start()
        sids = {i: w.register_schema(x.name, x.encoding, x.data) for i, x in summary.schemas.items()}
        cids = {i: w.register_channel(c.topic, c.message_encoding, sids[c.schema_id])
                for i, c in summary.channels.items()}
        for _s, ch, m in reader.iter_messages():
            w.add_message(cids[ch.id], m.log_time, m.data, m.publish_time, m.sequence)
        for a in reader.iter_attachments():
            w.add_attachment(a.create_time, a.log_time, a.name, a.media_type, a.data)
        for m in reader.iter_metadata():
            w.add_metadata(m.name, dict(m.metadata))
        w.finish()
    return dst


def flip_middle_chunk(src: Path, dst: Path):
    """A copy of `src` with bytes flipped inside the compressed records of its middle chunk; returns that
    chunk's index entry."""
    from mcap.reader import make_reader

    with open(src, "rb") as fh:
        chunks = sorted(make_reader(fh).get_summary().chunk_indexes, key=lambda c: c.chunk_start_offset)
    assert len(chunks) >= 5
    victim = chunks[len(chunks) // 2]
    data = bytearray(src.read_bytes())
    at = victim.chunk_start_offset + victim.chunk_length - 200
    data[at: at + 64] = bytes(b ^ 0xFF for b in data[at: at + 64])
    dst.write_bytes(bytes(data))
    return victim
