"""Reading one voyage in each message encoding: `read_log` (decode into polars columns) against the library's own
decoding loop (`make_reader(...).iter_decoded_messages()` with mcap-ros2-support's or mcap-protobuf-support's
decoder factory, or `json.loads` for JSON), on the fault-free speed log written again as ROS 2 CDR and as
protobuf (tests/loggers.py shapes).

    python -m benchmarks.speed.encodings --hours 24

Each measurement in a fresh process. Results: benchmarks/results/encodings.json.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from .run import ROOT, make_log, measure

OURS = """
import json, sys, time
from dpfdi_batch.logio import read_log
t0 = time.perf_counter()
raw = read_log(sys.argv[1])
print(json.dumps({"seconds": time.perf_counter() - t0, "messages": sum(t.count for t in raw.topics.values()),
                  "warnings": len(raw.warnings)}))
"""

LIBRARY = """
import json, sys, time
from mcap.reader import make_reader
t0 = time.perf_counter()
n = 0
with open(sys.argv[1], "rb") as fh:
    if sys.argv[2] == "json":
        for _s, _c, m in make_reader(fh).iter_messages():
            json.loads(m.data)
            n += 1
    else:
        if sys.argv[2] == "cdr":
            from mcap_ros2.decoder import DecoderFactory
        else:
            from mcap_protobuf.decoder import DecoderFactory
        for _s, _c, _m, _d in make_reader(fh, decoder_factories=[DecoderFactory()]).iter_decoded_messages():
            n += 1
print(json.dumps({"seconds": time.perf_counter() - t0, "messages": n}))
"""


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--hours", type=float, default=24.0)
    ap.add_argument("--data", type=Path, default=ROOT / "benchmarks" / "data" / "speed")
    ap.add_argument("--results", type=Path, default=ROOT / "benchmarks" / "results" / "encodings.json")
    args = ap.parse_args(argv)
    sys.path.insert(0, str(ROOT))
    from tests.loggers import protobuf_shape, ros2_shape

    src = make_log(args.hours, args.data)
    logs = {"json": src}
    for enc, shape in (("cdr", ros2_shape), ("protobuf", protobuf_shape)):
        path = args.data / f"{src.stem}.{enc}.mcap"
        if not path.exists():
            shape(src, path)
        logs[enc] = path
    rows = []
    for enc, path in logs.items():
        row = {"encoding": enc, "hours": args.hours, "file_mb": path.stat().st_size / 1e6,
               "read_log": measure(OURS, str(path)), "library_loop": measure(LIBRARY, str(path), enc)}
        rows.append(row)
        print(f"{enc}: read_log {row['read_log']['seconds']:.1f} s ({row['read_log']['messages']} messages), library "
              f"{row['library_loop']['seconds']:.1f} s ({row['library_loop']['messages']})", flush=True)
    args.results.write_text(json.dumps(rows, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
