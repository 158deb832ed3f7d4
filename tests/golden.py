"""What a run of `analyze` produced, as a fingerprint that stays the same while behaviour does: the summary (tool
version aside), the wind fit file, and of the annotated MCAP every message (topic, times, a digest of the
payload), its summary attachment and its analysis metadata (the command aside). Figures and the HTML page are
left out: their bytes change with matplotlib's version and the page holds the time it was made.

`python -m tests.golden` writes the fingerprints of the sample logs the tests compare against
(tests/golden_outputs/), after a change meant to alter the outputs; the commit says why they changed.
"""

from __future__ import annotations

import hashlib
import json
import sys
import tempfile
from pathlib import Path

from mcap.reader import make_reader

GOLDEN_DIR = Path(__file__).parent / "golden_outputs"
GOLDEN = {"bow_two_episodes": {}, "vessel_style_main_port": {"report": False}}  # stem -> analyze_file options


def _summary(doc: dict) -> dict:
    return {k: v for k, v in doc.items() if k != "tool_version"}


def _annotated(path: Path) -> dict:
    with open(path, "rb") as fh:
        reader = make_reader(fh, validate_crcs=True)
        digest = hashlib.sha256()
        counts: dict[str, int] = {}
        for _schema, channel, m in reader.iter_messages(log_time_order=False):
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
            digest.update(f"{channel.topic}|{m.log_time}|{m.publish_time}|".encode() + hashlib.sha256(m.data).digest())
        attachments = {a.name: a.data for a in reader.iter_attachments()}
        meta = {md.name: dict(md.metadata) for md in reader.iter_metadata()}
    summary = next(v for k, v in attachments.items() if k.endswith(".summary.json"))
    analysis = {k: v for k, v in meta.get("dpfdi.analysis", {}).items() if k not in ("command", "tool_version")}
    return {"messages": counts, "messages_sha256": digest.hexdigest(), "attachments": sorted(attachments),
            "summary": _summary(json.loads(summary)), "metadata": {**meta, "dpfdi.analysis": analysis}}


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
