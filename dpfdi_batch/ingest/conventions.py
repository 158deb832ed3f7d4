"""Conventions of real loggers, turned into the columns the rest of ingest reads: NMEA 0183 sentences (position,
heading, wind), heading from a quaternion (NED or ENU/REP-103 yaw), body velocities in ROS axes (x forward,
y port, z up), wind as a vector on earth or body axes, one topic keyed by thruster. Each adds derived topics or
columns (named `topic#kind`, `topic[thruster]` or `~...`, which no log field is) and points the pipeline at
them, so that resampling and units stay in one place."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import polars as pl

from ..errors import LogReadError
from ..logio.reader import RawLog, TopicData
from . import nmea
from .pipeline import Pipeline, vector_reference

HEADING, SPEED, FROM = "~heading_rad", "~wind_speed", "~wind_from_rad"
V_STARBOARD, R_DOWN = "~v_starboard", "~r_down"


def quaternion_yaw(x: pl.Expr, y: pl.Expr, z: pl.Expr, w: pl.Expr) -> pl.Expr:
    """Rotation about the vertical axis of a unit quaternion (rad), as the frame's own yaw."""
    return pl.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def _usable(topics: dict[str, TopicData], path, topic: str, fields: list[str], what: str) -> TopicData | None:
    """The topic where the log has messages on it (None: the caller reports it missing, with the log's topic list);
    a field it lacks is an error naming the topic and its fields."""
    td = topics.get(topic)
    if td is None or not td.count:
        return None
    missing = [f for f in fields if f not in td.frame.columns]
    if missing:
        raise LogReadError(f"{path}: topic {topic} has no field {missing[0]!r} for the {what}"
                           f"{td.left_out_note(missing[0])}; its fields are {td.frame.columns}")
    return td


def apply_conventions(raw: RawLog, pipe: Pipeline) -> tuple[RawLog, Pipeline]:
    """The log with derived columns for every convention the pipeline names, and the pipeline reading them."""
    topics = dict(raw.topics)
    warnings = list(raw.warnings)

    def sentences(topic: str, field: str, kind: str, parse) -> str:
        """A topic of the sentences' parsed columns (`topic#kind`), its times those of the sentences used."""
        td = _usable(topics, raw.path, topic, [field], "NMEA sentences")
        if td is None:
            return topic
        name = f"{topic}#{kind}"
        frame, rows, left_out = parse(td.frame[field])
        if left_out:
            warnings.append(f"topic {topic}: {left_out} {kind} sentences with a bad checksum or flagged invalid "
                            "were left out")
        topics[name] = replace(td, topic=name, log_time_ns=td.log_time_ns[rows], frame=frame)
        return name

    pos = pipe.position
    if pos.nmea:
        topic = sentences(pos.topic, pos.nmea, "GGA/GNS", nmea.position)
        pipe = replace(pipe, position=replace(pos, topic=topic, first="lat_deg", second="lon_deg"))
    if pipe.heading.nmea:
        hd = pipe.heading
        topic = sentences(hd.topic, hd.nmea, "HDT/THS", nmea.heading)
        pipe = replace(pipe, heading=replace(hd, topic=topic, field="heading_deg", unit="deg"))
    if pipe.wind.nmea:
        wd = pipe.wind
        topic = sentences(wd.topic, wd.nmea, "MWV", lambda s: nmea.wind(s, wd.reference))
        pipe = replace(pipe, wind=replace(wd, topic=topic, speed="speed_mps", speed_unit="mps", angle="angle_deg",
                                          angle_unit="deg"))

    def add(topic: str, exprs: list[pl.Expr]) -> None:
        topics[topic] = replace(topics[topic], frame=topics[topic].frame.with_columns(exprs))

    hd = pipe.heading
    if hd.quaternion:
        q = [f"{hd.quaternion}.{c}" for c in "xyzw"]
        if _usable(topics, raw.path, hd.topic, q, "heading quaternion"):
            yaw = quaternion_yaw(*(pl.col(c).cast(pl.Float64) for c in q))
            add(hd.topic, [(np.pi / 2 - yaw if hd.frame == "enu" else yaw).alias(HEADING)])
        pipe = replace(pipe, heading=replace(hd, field=HEADING, unit="rad"))
    vm = pipe.velocity
    if vm is not None and vm.frame == "flu":
        if _usable(topics, raw.path, vm.topic, [vm.v, vm.r], "velocity"):
            add(vm.topic, [(-pl.col(vm.v).cast(pl.Float64)).alias(V_STARBOARD),
                           (-pl.col(vm.r).cast(pl.Float64)).alias(R_DOWN)])
        pipe = replace(pipe, velocity=replace(vm, v=V_STARBOARD, r=R_DOWN, frame="frd"))
    wd = pipe.wind
    if wd.x:
        if _usable(topics, raw.path, wd.topic, [wd.x, wd.y], "wind vector"):
            sign = 1.0 if wd.blowing == "to" else -1.0
            cx, cy = (sign * pl.col(c).cast(pl.Float64) for c in (wd.x, wd.y))
            # where the air goes, as (north, east) on earth or (forward, starboard) on the hull
            a, b = {"ned": (cx, cy), "enu": (cy, cx), "frd": (cx, cy), "flu": (cx, -cy)}[wd.frame]
            add(wd.topic, [(a * a + b * b).sqrt().alias(SPEED), pl.arctan2(-b, -a).alias(FROM)])
        pipe = replace(pipe, wind=replace(wd, speed=SPEED, angle=FROM, angle_unit="rad",
                                          reference=vector_reference(wd.frame)))
    th = pipe.thrust
    if th.layout == "keyed":
        td = _usable(topics, raw.path, th.topic, [th.key, th.field], "keyed thrust")
        if td is not None:
            per, left_out = split_by_key(td, th.key, th.field, dict(th.keys))
            topics.update(per)
            if left_out:
                warnings.append(f"topic {th.topic}: messages for thruster ids {left_out[:5]} that thrust.keys does "
                                "not name were left out")
        template = th.topic.replace("{", "{{").replace("}", "}}") + "[{name}]"
        pipe = replace(pipe, thrust=replace(th, layout="per_thruster", topic=template))
    return replace(raw, topics=topics, warnings=tuple(warnings)), pipe


def split_by_key(td: TopicData, key: str, field: str, names: dict[str, str]) -> tuple[dict[str, TopicData], list[str]]:
    """One topic that carries every thruster (a thruster-id field beside the value) as one topic per thruster
    name of the table (`topic[name]`), and the ids in the log that the table does not name."""
    col = td.frame[key]
    if col.dtype.is_float():  # 3.0 and "3" name the same thruster
        col = col.cast(pl.Int64, strict=False)
    ids = col.cast(pl.String, strict=False).fill_null("").to_numpy()
    out = {}
    for value, name in names.items():
        sel = ids == value
        out[f"{td.topic}[{name}]"] = replace(td, topic=f"{td.topic}[{name}]", log_time_ns=td.log_time_ns[sel],
                                             frame=td.frame.filter(pl.Series(sel)).select(field))
    return out, sorted(set(ids.tolist()) - set(names) - {""})
