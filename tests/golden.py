"""What a run of `analyze` produced, as a fingerprint that stays the same while behaviour does: the summary (tool
version aside), the wind fit file, and of the annotated MCAP every message (topic, times, a digest of the
payload), its summary attachment and its analysis metadata (the command aside). Figures and the HTML page are
left out: their bytes change with matplotlib's version and the page holds the time it was made.

Numbers are compared to a relative 1e-7 (`differences`), not bit for bit: the same wheels give results that differ
in the last digits on another CPU (numpy and OpenBLAS pick kernels by instruction set), and a fingerprint that
held only on the machine that wrote it would fail a fresh CI machine. So the messages this tool writes (JSON) are
fingerprinted by their structure (keys, strings, times; digest) and each numeric field's sums over the topic; the
input's messages, copied byte for byte, by a digest of their bytes.

`python -m tests.golden` writes the fingerprints of the sample logs the tests compare against
(tests/golden_outputs/), after a change meant to alter the outputs; the commit says why they changed.
"""

from __future__ import annotations

import hashlib
import json
import math
import sys
import tempfile
from pathlib import Path

from mcap.reader import make_reader

GOLDEN_DIR = Path(__file__).parent / "golden_outputs"
GOLDEN = {"bow_two_episodes": {}, "vessel_style_main_port": {"report": False}}  # stem -> analyze_file options


def _summary(doc: dict) -> dict:
    return {k: v for k, v in doc.items() if k != "tool_version"}


REL = 1e-7  # numbers agree to this (relative) or to ABS
ABS = 1e-9


def _numbers_masked(value, path: str, sums: dict[str, list[float]]):
    """`value` with every number replaced by a marker, its numbers added to `sums` by their field path (the sum of
    the positive ones and of the negative ones: no cancellation, so each agrees across machines to REL)."""
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return value
    if isinstance(value, (int, float)):
        both = sums.setdefault(path, [0.0, 0.0])
        both[value < 0] += float(value)
        return "#"
    if isinstance(value, list):
        return [_numbers_masked(v, f"{path}[]", sums) for v in value]
    return {k: _numbers_masked(v, f"{path}.{k}", sums) for k, v in sorted(value.items())}


def _annotated(path: Path) -> dict:
    with open(path, "rb") as fh:
        reader = make_reader(fh, validate_crcs=True)
        copied, written = hashlib.sha256(), hashlib.sha256()
        counts: dict[str, int] = {}
        sums: dict[str, dict[str, list[float]]] = {}  # topic -> field path -> [positive, negative] sums
        for _schema, channel, m in reader.iter_messages(log_time_order=False):
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
            head = f"{channel.topic}|{m.log_time}|{m.publish_time}|".encode()
            if channel.topic.startswith("/dpfdi/") and channel.message_encoding == "json":
                masked = _numbers_masked(json.loads(m.data), "", sums.setdefault(channel.topic, {}))
                written.update(head + json.dumps(masked, sort_keys=True).encode())
            else:
                copied.update(head + hashlib.sha256(m.data).digest())
        attachments = {a.name: a.data for a in reader.iter_attachments()}
        meta = {md.name: {k: _parsed(v) for k, v in md.metadata.items()} for md in reader.iter_metadata()}
    summary = next(v for k, v in attachments.items() if k.endswith(".summary.json"))
    analysis = {k: v for k, v in meta.get("dpfdi.analysis", {}).items() if k not in ("command", "tool_version")}
    return {"messages": counts, "copied_sha256": copied.hexdigest(), "written_sha256": written.hexdigest(),
            "written_sums": sums, "attachments": sorted(attachments), "summary": _summary(json.loads(summary)),
            "metadata": {**meta, "dpfdi.analysis": analysis}}


def _parsed(text: str):
    """A metadata value that is JSON as its value (its numbers compared as numbers), else the text."""
    try:
        return json.loads(text)
    except ValueError:
        return text


def differences(got, want, path: str = "") -> list[str]:
    """Where two fingerprints differ: numbers beyond REL/ABS, anything else not equal."""
    if isinstance(got, bool) or isinstance(want, bool) or not (
            isinstance(got, (int, float)) and isinstance(want, (int, float))):
        if isinstance(got, dict) and isinstance(want, dict):
            keys = sorted(set(got) | set(want))
            return [d for k in keys for d in (differences(got[k], want[k], f"{path}.{k}") if k in got and k in want
                                              else [f"{path}.{k}: only in {'got' if k in got else 'golden'}"])]
        if isinstance(got, list) and isinstance(want, list) and len(got) == len(want):
            pairs = enumerate(zip(got, want, strict=True))
            return [d for i, (g, w) in pairs for d in differences(g, w, f"{path}[{i}]")]
        return [] if got == want else [f"{path}: {str(got)[:80]} != golden {str(want)[:80]}"]
    if math.isclose(got, want, rel_tol=REL, abs_tol=ABS) or (math.isnan(got) and math.isnan(want)):
        return []
    return [f"{path}: {got!r} != golden {want!r}"]


def fingerprint(out: Path, stem: str) -> dict:
    """The fingerprint of the outputs of `stem` in `out`."""
    doc = json.loads((out / f"{stem}.summary.json").read_text())
    fit = out / f"{stem}.windfit.json"
    annotated = out / f"{stem}.annotated.mcap"
    return {"summary": _summary(doc), "outputs": doc["outputs"],
            "windfit": json.loads(fit.read_text()) if fit.exists() else None,
            "annotated": _annotated(annotated) if annotated.exists() else None}


def golden(stem: str) -> dict:
    return json.loads((GOLDEN_DIR / f"{stem}.json").read_text())


def main() -> int:
    from dpfdi_batch.runner import analyze_file

    from .conftest import sample_path

    GOLDEN_DIR.mkdir(exist_ok=True)
    for stem, options in GOLDEN.items():
        with tempfile.TemporaryDirectory() as tmp:
            analyze_file(sample_path(stem), Path(tmp), command=f"dpfdi-batch analyze {stem}.mcap", **options)
            (GOLDEN_DIR / f"{stem}.json").write_text(json.dumps(fingerprint(Path(tmp), stem), indent=1) + "\n")
        print(f"wrote {GOLDEN_DIR / stem}.json", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
