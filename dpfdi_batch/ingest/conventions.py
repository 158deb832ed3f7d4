"""Frame conventions of real loggers, turned into the columns the rest of ingest reads: heading from a quaternion
(NED or ENU/REP-103 yaw), body velocities in ROS axes (x forward, y port, z up), wind as a vector in an earth or
body frame. Each adds derived columns (named `~...`, which no log field is) to the topic's frame and points the
pipeline at them, so that resampling and units stay in one place."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import polars as pl

from ..errors import LogReadError
from ..logio.reader import RawLog
from .pipeline import Pipeline, vector_reference

HEADING, SPEED, FROM = "~heading_rad", "~wind_speed", "~wind_from_rad"
V_STARBOARD, R_DOWN = "~v_starboard", "~r_down"


def quaternion_yaw(x: pl.Expr, y: pl.Expr, z: pl.Expr, w: pl.Expr) -> pl.Expr:
    """Rotation about the vertical axis of a unit quaternion (rad), as the frame's own yaw."""
    return pl.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def _need(raw: RawLog, topic: str, fields: list[str], what: str) -> pl.DataFrame:
    td = raw.topics.get(topic)
    if td is None or not td.count:
        return pl.DataFrame()  # missing topics are reported by the caller, with the log's topic list
    missing = [f for f in fields if f not in td.frame.columns]
    if missing:
        raise LogReadError(f"{raw.path}: topic {topic} has no field {missing[0]!r} for the {what}; its fields are "
                           f"{td.frame.columns}")
    return td.frame


def apply_conventions(raw: RawLog, pipe: Pipeline) -> tuple[RawLog, Pipeline]:
    """The log with derived columns for every convention the pipeline names, and the pipeline reading them."""
    topics = dict(raw.topics)

    def add(topic: str, exprs: list[pl.Expr]) -> None:
        topics[topic] = replace(topics[topic], frame=topics[topic].frame.with_columns(exprs))

    hd = pipe.heading
    if hd.quaternion:
        q = [f"{hd.quaternion}.{c}" for c in "xyzw"]
        if _need(raw, hd.topic, q, "heading quaternion").width:
            yaw = quaternion_yaw(*(pl.col(c).cast(pl.Float64) for c in q))
            add(hd.topic, [(np.pi / 2 - yaw if hd.frame == "enu" else yaw).alias(HEADING)])
        pipe = replace(pipe, heading=replace(hd, field=HEADING, unit="rad"))
    vm = pipe.velocity
    if vm is not None and vm.frame == "flu":
        if _need(raw, vm.topic, [vm.v, vm.r], "velocity").width:
            add(vm.topic, [(-pl.col(vm.v).cast(pl.Float64)).alias(V_STARBOARD),
                           (-pl.col(vm.r).cast(pl.Float64)).alias(R_DOWN)])
        pipe = replace(pipe, velocity=replace(vm, v=V_STARBOARD, r=R_DOWN, frame="frd"))
    wd = pipe.wind
    if wd.x:
        if _need(raw, wd.topic, [wd.x, wd.y], "wind vector").width:
            sign = 1.0 if wd.blowing == "to" else -1.0
            cx, cy = (sign * pl.col(c).cast(pl.Float64) for c in (wd.x, wd.y))
            # where the air goes, as (north, east) on earth or (forward, starboard) on the hull
            a, b = {"ned": (cx, cy), "enu": (cy, cx), "frd": (cx, cy), "flu": (cx, -cy)}[wd.frame]
            add(wd.topic, [(a * a + b * b).sqrt().alias(SPEED), pl.arctan2(-b, -a).alias(FROM)])
        pipe = replace(pipe, wind=replace(wd, speed=SPEED, angle=FROM, angle_unit="rad",
                                          reference=vector_reference(wd.frame)))
    return replace(raw, topics=topics), pipe
