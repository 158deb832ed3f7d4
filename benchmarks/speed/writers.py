"""Which MCAP writer for the messages the annotated copy adds: the project's numpy chunk packer
(`dpfdi_batch.logio.records.RecordWriter`), the mcap library's Python `Writer`, and foxglove-sdk's native writer
(`pip install 'dpfdi-batch[bench]'`), on the same payloads; and formatting the payloads with f-strings against
polars' `write_ndjson`.

    python -m benchmarks.speed.writers --messages 1000000

Each output is opened again with the mcap library and its message count checked. Results:
benchmarks/results/writers.json.
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import numpy as np
import polars as pl
from mcap.reader import make_reader

from dpfdi_batch.logio.records import Payloads, RecordWriter

ROOT = Path(__file__).resolve().parents[2]
SCHEMA = b'{"type":"object"}'


def _series(n: int) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(1)
    r, lim = np.abs(rng.normal(0.5, 0.3, n)), 1.0 + rng.random(n)
    return {"r_m": np.round(r, 4), "limit_m": np.round(lim, 4), "ratio": np.round(r / lim, 4),
            "window_start_s": np.round(np.arange(n) * 0.5 // 60 * 60, 1)}


def _count(path: Path) -> int:
    with open(path, "rb") as fh:
        return make_reader(fh).get_summary().statistics.message_count


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--messages", type=int, default=1_000_000)
    ap.add_argument("--results", type=Path, default=ROOT / "benchmarks" / "results" / "writers.json")
    args = ap.parse_args(argv)
    n = args.messages
    cols = _series(n)
    times = (1_765_000_000_000_000_000 + np.arange(n, dtype=np.int64) * 500_000_000)
    row: dict = {"messages": n}

    t0 = time.perf_counter()
    fstrings = [f'{{"r_m":{a},"limit_m":{b},"ratio":{c},"window_start_s":{d}}}'.encode() for a, b, c, d in
                zip(*(cols[k].tolist() for k in cols), strict=True)]
    row["format_fstrings_s"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    lines = Payloads.from_lines(pl.DataFrame(cols).write_ndjson().encode())
    row["format_polars_ndjson_s"] = time.perf_counter() - t0
    assert len(lines) == n and json.loads(lines.blob[: lines.lengths[0]]) == json.loads(fstrings[0])

    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp)
        t0 = time.perf_counter()
        with open(out / "records.mcap", "wb") as fh:
            w = RecordWriter(fh)
            w.start("", "bench")
            cid = w.add_channel("/dpfdi/residual", "json", w.add_schema("dpfdi.Residual", "jsonschema", SCHEMA), {})
            w.add_messages(np.full(n, cid), np.arange(n), times, times, lines)
            w.finish()
        row["recordwriter_s"] = time.perf_counter() - t0
        row["recordwriter_count"] = _count(out / "records.mcap")

        from mcap.writer import CompressionType, Writer

        t0 = time.perf_counter()
        with open(out / "mcap.mcap", "wb") as fh:
            w = Writer(fh, compression=CompressionType.ZSTD, chunk_size=1 << 20)
            w.start()
            cid = w.register_channel("/dpfdi/residual", "json", w.register_schema("dpfdi.Residual", "jsonschema",
                                                                                  SCHEMA))
            for i, (t, p) in enumerate(zip(times.tolist(), fstrings, strict=True)):
                w.add_message(cid, log_time=t, data=p, publish_time=t, sequence=i)
            w.finish()
        row["mcap_writer_s"] = time.perf_counter() - t0
        row["mcap_writer_count"] = _count(out / "mcap.mcap")

        try:
            import foxglove
        except ImportError:
            row["foxglove_sdk_s"] = None
        else:
            t0 = time.perf_counter()
            with foxglove.open_mcap(out / "fox.mcap"):
                ch = foxglove.Channel("/dpfdi/residual", message_encoding="json",
                                      schema=foxglove.Schema(name="dpfdi.Residual", encoding="jsonschema",
                                                             data=SCHEMA))
                for t, p in zip(times.tolist(), fstrings, strict=True):
                    ch.log(p, log_time=t)
            row["foxglove_sdk_s"] = time.perf_counter() - t0
            row["foxglove_sdk_count"] = _count(out / "fox.mcap")
    print(json.dumps(row, indent=1))
    args.results.parent.mkdir(parents=True, exist_ok=True)
    args.results.write_text(json.dumps(row, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
