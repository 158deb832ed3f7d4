"""Reading the project's TOML definition files (vessels, pipelines, scenarios) with errors that name the file."""

from __future__ import annotations

import tomllib
from pathlib import Path

from .errors import DpfdiError


def read_toml(path, error: type[DpfdiError], what: str) -> tuple[dict, str]:
    """Parse a TOML file given as a path or an importlib Traversable; returns the document and its text."""
    name = str(path)
    try:
        text = Path(path).read_text(encoding="utf-8") if isinstance(path, (str, Path)) else path.read_text()
        return tomllib.loads(text), text
    except OSError as err:
        raise error(f"{name}: cannot read {what}: {err.strerror or err}") from err
    except UnicodeDecodeError as err:
        raise error(f"{name}: {what} is not UTF-8 text") from err
    except tomllib.TOMLDecodeError as err:
        raise error(f"{name}: not valid TOML: {err}") from err
