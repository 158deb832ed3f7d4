"""Strings from logs, vessel files and file names made safe for where they go: a terminal, HTML, a file name.

A log can hold anything in a topic, schema or vessel name: terminal escapes (an OSC title sequence, screen
clears), newlines that forge an `error:` line, bidi overrides that reorder what a reader sees. They are shown
escaped, never obeyed.
"""

from __future__ import annotations

import html
import re

# C0 and C1 controls, DEL, and the bidi embedding/override/isolate marks
_UNSAFE = re.compile("[\x00-\x1f\x7f-\x9f\u200e\u200f\u202a-\u202e\u2066-\u2069]")


def _escaped(ch: str) -> str:
    code = ord(ch)
    return {"\n": "\\n", "\r": "\\r", "\t": "\\t"}.get(ch, f"\\x{code:02x}" if code < 0x100 else f"\\u{code:04x}")


def for_terminal(text: object) -> str:
    """One line for stdout or stderr: every control or bidi character written as a visible escape."""
    return _UNSAFE.sub(lambda m: _escaped(m.group()), str(text))


def for_html(text: object) -> str:
    """HTML-escaped text with control and bidi characters shown as visible escapes."""
    return html.escape(for_terminal(text), quote=True)


def for_markdown(text: object) -> str:
    """Text for Markdown prose and code spans: every unprintable character (controls, line separators) as "?",
    backticks as quotes so that a code span cannot be closed early."""
    return "".join(c if c.isprintable() else "?" for c in str(text)).replace("`", "'")


def file_name(name: object, fallback: str = "unnamed") -> str:
    """A name that is safe as one path component: letters, digits, dot, dash and underscore only, no `..`, no
    leading dot or dash."""
    slug = re.sub(r"[^A-Za-z0-9._-]+", "_", str(name))
    slug = re.sub(r"\.{2,}", "_", slug).lstrip(".-_").rstrip("_")
    return slug or fallback
