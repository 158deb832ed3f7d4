"""The summary's contract (CONTRACT.md section 3, version 1.2) as the project's own check.

The types and required keys are `schemas/dpfdi.Summary.json`, checked with jsonschema; the rules a JSON
Schema cannot state (probabilities sum to 1, the named thruster is among them, onset at or before
detection inside its interval, a reserve's lowest at or below its median) are checked here, so a clone anywhere
can verify what `analyze` writes.
"""

from __future__ import annotations

import json
import math
from functools import cache

from jsonschema import Draft202012Validator

from ..resources import schema_text

SUMMARY_SCHEMA = "dpfdi.Summary"


@cache
def _validator() -> Draft202012Validator:
    return Draft202012Validator(json.loads(schema_text(SUMMARY_SCHEMA)))


def summary_problems(doc: dict) -> list[str]:
    """Every way `doc` departs from the contract, one line each; empty when it conforms."""
    out = [f"{'/'.join(map(str, e.absolute_path)) or '(top)'}: {e.message}"
           for e in sorted(_validator().iter_errors(doc), key=lambda e: list(map(str, e.absolute_path)))]
    if out:
        return out
    if not isinstance(doc["start_ns"], int):  # JSON Schema takes 1.7e18 for an integer; the contract does not
        out.append(f"start_ns: {doc['start_ns']!r} is not an integer number of nanoseconds")
    for i, ep in enumerate(doc["episodes"]):
        p = ep["probabilities"]
        if p and not math.isclose(sum(p.values()), 1.0, abs_tol=1e-3):
            out.append(f"episodes/{i}: probabilities sum to {sum(p.values()):.4f}, not 1")
        if ep["thruster"] is not None and ep["thruster"] not in p:
            out.append(f"episodes/{i}: thruster {ep['thruster']!r} is not among the probabilities")
        onset = ep.get("onset_s")
        if onset is not None:
            if onset > ep["detected_at_s"] + 1e-6:
                out.append(f"episodes/{i}: onset_s {onset} is after detected_at_s {ep['detected_at_s']}")
            interval = ep.get("onset_interval_s")
            if interval is None or not interval[0] <= onset <= interval[1]:
                out.append(f"episodes/{i}: onset_interval_s {interval} does not hold onset_s {onset}")
    for case, r in (doc.get("reserve") or {}).items():
        if isinstance(r, dict) and "min" in r and r["min"] > r["median"] + 1e-9:
            out.append(f"reserve/{case}: min {r['min']} is above its median {r['median']}")
    return out
