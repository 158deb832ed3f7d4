"""Which vessel file a log of a fleet belongs to, for `batch --vessels DIR`.

The rule, first match wins:
1. `DIR/vessels.toml`, if present: `[logs]` maps glob patterns (matched against the log's path relative to the
   batch's inputs, and against its file name) to vessel files (relative to DIR);
2. the vessel the log names: a metadata record's `vessel` entry, else the `[vessel] name` of its attached
   `vessel.toml`;
3. the name of the log's folder.
A name is looked up as `DIR/<name>.toml` (case-insensitive, spaces and dashes as underscores) and then as the
`[vessel] name` of any `DIR/*.toml`. A log whose vessel cannot be resolved is an error for that log, never a
silent default.
"""

from __future__ import annotations

import fnmatch
import re
import tomllib
from pathlib import Path

from ..errors import DpfdiError, VesselFileError
from ..tomlfile import read_toml

MAPPING = "vessels.toml"


def _key(name: str) -> str:
    return re.sub(r"[\s\-]+", "_", name.strip().lower())


def _names_in_log(log: Path) -> list[str]:
    """Vessel names the log itself gives, from its summary-indexed metadata and attachments (no full read)."""
    from mcap.reader import make_reader

    out: list[str] = []
    try:
        with open(log, "rb") as fh:
            reader = make_reader(fh)
            for meta in reader.iter_metadata():
                if meta.metadata.get("vessel"):
                    out.append(meta.metadata["vessel"])
            for att in reader.iter_attachments():
                if att.name == "vessel.toml":
                    name = tomllib.loads(bytes(att.data).decode("utf-8")).get("vessel", {}).get("name")
                    if isinstance(name, str) and name:
                        out.append(name)
    except Exception:  # a damaged or unindexed log names no vessel here; the analysis says why
        return out
    return out


def _by_name(name: str, folder: Path) -> Path | None:
    direct = {_key(p.stem): p for p in folder.glob("*.toml") if p.name != MAPPING}
    if _key(name) in direct:
        return direct[_key(name)]
    for p in sorted(direct.values()):
        try:
            doc, _ = read_toml(p, VesselFileError, "vessel")
        except DpfdiError:
            continue
        if isinstance(doc.get("vessel"), dict) and _key(str(doc["vessel"].get("name", ""))) == _key(name):
            return p
    return None


def vessel_for(log: Path, folder: Path, relative: str) -> tuple[Path, str]:
    """The vessel file of `log` in `folder` and which rule found it; raises DpfdiError naming what was tried."""
    mapping = folder / MAPPING
    tried: list[str] = []
    if mapping.is_file():
        doc, _ = read_toml(mapping, VesselFileError, "vessel mapping")
        for pattern, target in (doc.get("logs") or {}).items():
            if fnmatch.fnmatch(relative, pattern) or fnmatch.fnmatch(log.name, pattern):
                path = folder / str(target)
                if not path.is_file():
                    raise DpfdiError(f"{log}: {mapping} maps it ({pattern!r}) to {path}, which does not exist")
                return path, f"{MAPPING} pattern {pattern!r}"
        tried.append(f"no pattern of {mapping} matches")
    for name in _names_in_log(log):
        path = _by_name(name, folder)
        if path is not None:
            return path, f"vessel {name!r} named in the log"
        tried.append(f"the log names vessel {name!r}, which no file in {folder} is")
    path = _by_name(log.parent.name, folder)
    if path is not None:
        return path, f"the log's folder {log.parent.name!r}"
    tried.append(f"no vessel file in {folder} is named after the log's folder {log.parent.name!r}")
    raise DpfdiError(f"{log}: no vessel file found: " + "; ".join(tried))
