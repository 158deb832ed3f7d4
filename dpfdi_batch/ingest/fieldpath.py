"""Field paths into arrays: `data[2]` (one element of an array field), `transforms[0].transform.translation.x`
(a field of one message of an array of messages) and `transforms[child_frame_id=base_link].transform.rotation.w`
(of the message whose field says so: a TF tree's frame, a diagnostic's name).

A decoded topic holds nested messages as dotted columns and arrays as list columns (logio/decoders.py); a path
with brackets starts at such a column and steps into it. Where a path selects by a field's value, the messages
without such an element are left out of the topic (a /tf message about another frame is no sample of this one).
"""

from __future__ import annotations

import re
from dataclasses import replace

import numpy as np
import polars as pl

from ..errors import LogReadError
from ..logio.reader import RawLog, TopicData

STEP = re.compile(r"\[(?P<index>\d+)\]|\[(?P<key>[^\]=]+)=(?P<value>[^\]]*)\]|\.(?P<field>[^.\[\]]+)")


def has_brackets(path: str) -> bool:
    return "[" in path


def _selector(key: str, value: str) -> pl.Expr:
    """The array elements whose (dotted) field `key` reads as `value` (quotes around it optional)."""
    expr = pl.element()
    for part in key.strip().split("."):
        expr = expr.struct.field(part)
    return expr.cast(pl.String) == value.strip().strip("\"'")


def path_expr(path: str, columns: list[str], where: str) -> tuple[pl.Expr, str] | None:
    """The expression of a bracketed path, and its selectors as text ("" when it selects by index only); None
    when the path's first part is no column (the caller names the fields there are). `where` names the topic."""
    base = path[: path.index("[")]
    if base not in columns:
        return None
    expr, selectors, pos, rest = pl.col(base), [], 0, path[len(base):]
    while pos < len(rest):
        m = STEP.match(rest, pos)
        if m is None:
            raise LogReadError(f"{where}: field path {path!r} cannot be read at {rest[pos:]!r}: a path steps on "
                               "with .field, [i] (from 0) or [field=value]")
        if m["index"] is not None:
            expr = expr.list.get(int(m["index"]), null_on_oob=True)
        elif m["key"] is not None:
            expr = expr.list.eval(pl.element().filter(_selector(m["key"], m["value"]))).list.first()
            selectors.append(m[0])
        else:
            expr = expr.struct.field(m["field"])
        pos = m.end()
    return expr.alias(path), "".join(selectors)


def _first_step_checked(td: TopicData, path: str, where: str) -> None:
    """The errors that say how to map an array: an index on a field that is not one, or past its longest."""
    base = td.frame[path[: path.index("[")]]
    m = STEP.match(path, path.index("["))
    if not isinstance(base.dtype, pl.List):
        raise LogReadError(f"{where} field {base.name!r} is {base.dtype}, not an array: map it as {base.name!r}, "
                           f"without {m[0] if m else '[...]'}")
    if m is not None and m["index"] is not None:
        i, longest = int(m["index"]), base.list.len().max()
        if longest is None or i >= longest:
            raise LogReadError(f"{where} field {base.name!r} has at most {longest or 0} entries, so it has no element "
                               f"[{i}] (elements count from 0)")


def with_paths(td: TopicData, paths: list[str], where: str) -> TopicData:
    """`td` with a column for each bracketed path of `paths`; with selectors, only the messages that have the
    selected element (every selector of one topic must be the same: the topic is one series of samples)."""
    exprs, selectors = [], set()
    for path in paths:
        if not has_brackets(path) or path in td.frame.columns:
            continue
        got = path_expr(path, td.frame.columns, where)
        if got is None:
            continue
        _first_step_checked(td, path, where)
        exprs.append(got[0])
        if got[1]:
            selectors.add(got[1])
    if not exprs:
        return td
    if len(selectors) > 1:
        raise LogReadError(f"{where}: the mapped fields select different elements ({', '.join(sorted(selectors))}); "
                           "map one element per topic")
    try:
        frame = td.frame.with_columns(exprs)
    except pl.exceptions.PolarsError as err:  # a .field on a number, a selector on numbers
        raise LogReadError(f"{where}: field paths {[e.meta.output_name() for e in exprs]} do not fit the "
                           f"topic's fields ({type(err).__name__}: {str(err).splitlines()[0]})") from err
    if not selectors:
        return replace(td, frame=frame)
    keep = np.ones(frame.height, dtype=bool)
    for e in exprs:
        keep &= frame[e.meta.output_name()].is_not_null().to_numpy()
    if not keep.any():
        raise LogReadError(f"{where}: no message has an element {selectors.pop()} (its messages were read, none "
                           "matched; `dpfdi-batch inspect` shows the values there are)")
    return replace(td, frame=frame.filter(pl.Series(keep)), log_time_ns=td.log_time_ns[keep])


def resolve_paths(raw: RawLog, fields_by_topic: dict[str, list[str]]) -> RawLog:
    """The log with the bracketed paths a mapping names resolved on each of their topics (before conventions
    read them: a quaternion inside a TF message is a heading like any other)."""
    topics = dict(raw.topics)
    for topic, paths in fields_by_topic.items():
        if topic in topics and any(has_brackets(p) for p in paths):
            topics[topic] = with_paths(topics[topic], paths, f"{raw.path}: topic {topic}")
    return replace(raw, topics=topics)
