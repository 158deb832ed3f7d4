"""Pipeline definitions (`pipelines/*.toml`): how a logger's topics and fields map onto the meanings the
analysis needs, with their units. The contract's two styles are pipelines like any other."""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass, replace

from ..errors import PipelineFileError
from ..resources import data_dir
from ..tomlfile import read_toml
from ..units import THRUST_UNITS

BUILTIN = ("osc", "vessel")


@dataclass(frozen=True)
class PositionMap:
    topic: str
    frame: str  # "ned" (fields in m) or "geodetic" (fields in deg, WGS-84)
    first: str  # north or latitude field
    second: str  # east or longitude field
    nmea: str = ""  # or a string field of NMEA 0183 sentences (GGA, GNS)


@dataclass(frozen=True)
class HeadingMap:
    topic: str
    field: str
    unit: str  # rad | deg
    quaternion: str = ""  # or the prefix of a quaternion's x, y, z, w fields ("pose.orientation")...
    frame: str = "ned"  # ...whose yaw is in this frame: ned (clockwise from north) | enu (REP-103: from east, CCW)
    nmea: str = ""  # or a string field of NMEA 0183 sentences (HDT, THS)


@dataclass(frozen=True)
class VelocityMap:
    topic: str
    u: str
    v: str
    r: str
    frame: str = "frd"  # body axes: frd (forward, starboard, down) | flu (ROS REP-103: forward, port, up)


@dataclass(frozen=True)
class SetpointMap:
    """The DP setpoint, local NED metres and heading in `unit` (optional: shown in reports, never analysed)."""

    topic: str
    north: str
    east: str
    heading: str
    unit: str  # rad | deg


@dataclass(frozen=True)
class ThrustMap:
    layout: str  # array | per_thruster | keyed
    topic: str  # for per_thruster, contains "{name}"
    field: str
    unit: str  # N | kN | percent (of the rating) | percent_rpm | percent_pitch (thrust as n|n|)
    angle: str = ""  # optional: the direction of thrust an azimuth thruster was commanded (an array beside the
    # thrust array, or a field of each thruster's topic); taken where present, for thrusters of kind azimuth
    angle_unit: str = "rad"  # rad | deg
    key: str = ""  # keyed: the field that says which thruster a message is about...
    keys: tuple[tuple[str, str], ...] = ()  # ...and its values (as text) against the vessel file's thruster names


@dataclass(frozen=True)
class WindMap:
    topic: str
    speed: str
    speed_unit: str  # mps | kn
    angle: str
    angle_unit: str  # rad | deg
    reference: str  # true | relative
    x: str = ""  # or the wind as a vector: its components' fields...
    y: str = ""
    frame: str = ""  # ...in this frame: ned | enu (earth: true wind) | frd | flu (body: relative wind)
    blowing: str = "to"  # the vector points where the air goes (to) or where it comes from (from)
    nmea: str = ""  # or a string field of NMEA 0183 MWV sentences (those of `reference`)


def vector_reference(frame: str) -> str:
    """A wind vector on earth axes is the true wind; on the hull's axes, the relative wind."""
    return "true" if frame in ("ned", "enu") else "relative"


@dataclass(frozen=True)
class Pipeline:
    """One logger's mapping plus the resampling parameters."""

    name: str
    description: str
    rate_hz: float
    max_gap_s: float
    position: PositionMap
    heading: HeadingMap
    thrust: ThrustMap
    wind: WindMap
    velocity: VelocityMap | None = None
    setpoint: SetpointMap | None = None
    source: str = ""

    def required_topics(self, thruster_names: tuple[str, ...]) -> list[str]:
        topics = [self.position.topic, self.heading.topic, self.wind.topic]
        if self.thrust.layout in ("array", "keyed"):
            topics.append(self.thrust.topic)
        else:
            topics += [self.thrust.topic.format(name=n) for n in thruster_names]
        return list(dict.fromkeys(topics))

    def fields_by_topic(self, topics: set[str]) -> dict[str, list[str]]:
        """Every field path the mapping reads, by topic (a per-thruster field on each of `topics` it matches)."""
        out: dict[str, list[str]] = {}

        def add(topic: str, *fields: str) -> None:
            out.setdefault(topic, []).extend(f for f in fields if f)

        pos, hd, wd, th = self.position, self.heading, self.wind, self.thrust
        add(pos.topic, pos.first, pos.second, pos.nmea)
        add(hd.topic, hd.field, hd.nmea, *([f"{hd.quaternion}.{c}" for c in "xyzw"] if hd.quaternion else []))
        add(wd.topic, wd.speed, wd.angle, wd.x, wd.y, wd.nmea)
        if self.velocity is not None:
            add(self.velocity.topic, self.velocity.u, self.velocity.v, self.velocity.r)
        if self.setpoint is not None:
            add(self.setpoint.topic, self.setpoint.north, self.setpoint.east, self.setpoint.heading)
        wanted = self.wants()
        per = [th.topic] if th.layout != "per_thruster" else [t for t in topics if wanted(t) and t not in out]
        for topic in per:
            add(topic, th.field, th.angle, th.key)
        return out

    def wants(self) -> Callable[[str], bool]:
        """The test of a topic name the reader decodes by: every topic this mapping reads (optional ones too), a
        per-thruster topic by its pattern, whatever the vessel's thruster names."""
        named = {self.position.topic, self.heading.topic, self.wind.topic}
        named |= {m.topic for m in (self.velocity, self.setpoint) if m is not None}
        if self.thrust.layout in ("array", "keyed"):
            named.add(self.thrust.topic)
            return named.__contains__
        head, _, tail = self.thrust.topic.partition("{name}")
        pattern = re.compile(re.escape(head) + ".+" + re.escape(tail) + r"\Z", re.DOTALL)
        return lambda topic: topic in named or pattern.match(topic) is not None


_CHOICES = {("position", "frame"): ("ned", "enu", "geodetic"), ("heading", "unit"): ("rad", "deg"),
            ("heading", "frame"): ("ned", "enu"), ("velocity", "frame"): ("frd", "flu"),
            ("wind", "frame"): ("ned", "enu", "frd", "flu"), ("wind", "blowing"): ("to", "from"),
            ("setpoint", "unit"): ("rad", "deg"),
            ("thrust", "layout"): ("array", "per_thruster", "keyed"), ("thrust", "unit"): THRUST_UNITS,
            ("thrust", "angle_unit"): ("rad", "deg"),
            ("wind", "speed_unit"): ("mps", "kn"), ("wind", "angle_unit"): ("rad", "deg"),
            ("wind", "reference"): ("true", "relative")}


def _str(doc: dict, section: str, key: str, name: str) -> str:
    table = doc.get(section)
    if not isinstance(table, dict):
        raise PipelineFileError(f"{name}: missing table [{section}]")
    if key not in table:
        raise PipelineFileError(f"{name}: missing key {section}.{key}")
    value = table[key]
    if not isinstance(value, str) or not value:
        raise PipelineFileError(f"{name}: {section}.{key} must be a non-empty string, got {value!r}")
    choices = _CHOICES.get((section, key))
    if choices and value not in choices:
        raise PipelineFileError(f"{name}: {section}.{key} must be one of {choices}, got {value!r}")
    return value


def _positive(doc: dict, key: str, name: str) -> float:
    value = doc["pipeline"].get(key)
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not value > 0:
        raise PipelineFileError(f"{name}: pipeline.{key} must be a positive number, got {value!r}")
    return float(value)


PIPELINE_KEYS = {
    "pipeline": {"name", "description", "rate_hz", "max_gap_s"},
    "position": {"topic", "frame", "north", "east", "latitude", "longitude", "nmea"},
    "heading": {"topic", "field", "unit", "quaternion", "frame", "nmea"},
    "velocity": {"topic", "u", "v", "r", "frame"},
    "thrust": {"layout", "topic", "field", "unit", "key", "keys", "angle", "angle_unit"},
    "wind": {"topic", "speed", "speed_unit", "angle", "angle_unit", "reference", "x", "y", "frame", "blowing",
             "nmea"},
    "setpoint": {"topic", "north", "east", "heading", "unit"},
}


def parse_pipeline(doc: dict, name: str) -> Pipeline:
    """Validate a parsed pipeline document; errors name the file and key."""
    known = {"pipeline", "position", "heading", "velocity", "thrust", "wind", "setpoint"}
    for section in doc:
        if section not in known:
            raise PipelineFileError(f"{name}: unknown section [{section}] (known: {sorted(known)})")
    for section, keys in PIPELINE_KEYS.items():
        table = doc.get(section, {})
        unknown = sorted(set(table) - keys) if isinstance(table, dict) else []
        if unknown:
            raise PipelineFileError(f"{name}: unknown key {section}.{unknown[0]} (known in [{section}]: "
                                    f"{sorted(keys)})")
    pname = _str(doc, "pipeline", "name", name)
    if "nmea" in doc.get("position", {}):
        position = PositionMap(_str(doc, "position", "topic", name), "geodetic", "", "",
                               _str(doc, "position", "nmea", name))
    else:
        frame = _str(doc, "position", "frame", name)
        keys = ("latitude", "longitude") if frame == "geodetic" else ("north", "east")  # enu: the same two, named
        position = PositionMap(_str(doc, "position", "topic", name), frame,
                               _str(doc, "position", keys[0], name), _str(doc, "position", keys[1], name))
    if "nmea" in doc.get("heading", {}):
        heading = HeadingMap(_str(doc, "heading", "topic", name), "", "deg", nmea=_str(doc, "heading", "nmea", name))
    elif "quaternion" in doc.get("heading", {}):
        heading = HeadingMap(_str(doc, "heading", "topic", name), "", "rad", _str(doc, "heading", "quaternion", name),
                             _str(doc, "heading", "frame", name))
    else:
        heading = HeadingMap(*(_str(doc, "heading", k, name) for k in ("topic", "field", "unit")))
    thrust = ThrustMap(*(_str(doc, "thrust", k, name) for k in ("layout", "topic", "field", "unit")),
                       *((_str(doc, "thrust", "angle", name), _str(doc, "thrust", "angle_unit", name))
                         if "angle" in doc["thrust"] else ()))
    if thrust.layout == "per_thruster" and "{name}" not in thrust.topic:
        raise PipelineFileError(f"{name}: thrust.topic must contain {{name}} when thrust.layout is per_thruster")
    if thrust.layout == "keyed":
        table = doc["thrust"].get("keys")
        if not isinstance(table, dict) or not table or not all(isinstance(v, str) and v for v in table.values()):
            raise PipelineFileError(f"{name}: thrust.keys must be a table of the log's thruster ids against the "
                                    "vessel file's thruster names, e.g. keys = {{ 1 = \"bow1\", 2 = \"bow2\" }}")
        thrust = replace(thrust, key=_str(doc, "thrust", "key", name),
                         keys=tuple((str(k), v) for k, v in table.items()))
    elif "key" in doc["thrust"] or "keys" in doc["thrust"]:
        raise PipelineFileError(f"{name}: thrust.key and thrust.keys belong to thrust.layout = \"keyed\"")
    if "nmea" in doc.get("wind", {}):
        wind = WindMap(_str(doc, "wind", "topic", name), "", "mps", "", "deg", _str(doc, "wind", "reference", name),
                       nmea=_str(doc, "wind", "nmea", name))
    elif "x" in doc.get("wind", {}):
        frame_w = _str(doc, "wind", "frame", name)
        blowing = _str(doc, "wind", "blowing", name) if "blowing" in doc["wind"] else "to"
        wind = WindMap(_str(doc, "wind", "topic", name), "", _str(doc, "wind", "speed_unit", name), "", "rad",
                       vector_reference(frame_w), _str(doc, "wind", "x", name),
                       _str(doc, "wind", "y", name), frame_w, blowing)
    else:
        wind = WindMap(*(_str(doc, "wind", k, name)
                         for k in ("topic", "speed", "speed_unit", "angle", "angle_unit", "reference")))
    velocity = None
    if "velocity" in doc:
        velocity = VelocityMap(*(_str(doc, "velocity", k, name) for k in ("topic", "u", "v", "r")),
                               _str(doc, "velocity", "frame", name) if "frame" in doc["velocity"] else "frd")
    setpoint = None
    if "setpoint" in doc:
        setpoint = SetpointMap(*(_str(doc, "setpoint", k, name) for k in ("topic", "north", "east", "heading", "unit")))
    description = doc["pipeline"].get("description", "")
    return Pipeline(pname, str(description), _positive(doc, "rate_hz", name), _positive(doc, "max_gap_s", name),
                    position, heading, thrust, wind, velocity, setpoint, name)


def load_pipeline(path) -> Pipeline:
    """Read a pipeline TOML from a path, or a built-in one by name ("osc", "vessel")."""
    if isinstance(path, str) and path in BUILTIN:
        path = data_dir("pipelines") / f"{path}.toml"
    from ..processing import PROCESSING

    not_a_mapping = (f"{path}: a processing pipeline, not a logger mapping: analyze and batch take it with "
                     "--pipeline; a logger mapping is osc, vessel or a file with a [position] table")
    if isinstance(path, str) and path in PROCESSING:
        raise PipelineFileError(not_a_mapping)
    doc, _text = read_toml(path, PipelineFileError, "pipeline")
    if "steps" in doc.get("pipeline", {}) and "position" not in doc:
        raise PipelineFileError(not_a_mapping)
    return parse_pipeline(doc, str(path))


def builtin_wants() -> Callable[[str], bool]:
    """The topics of any built-in style: what a log read without a mapping is decoded for."""
    tests = [load_pipeline(name).wants() for name in BUILTIN]
    return lambda topic: any(t(topic) for t in tests)


def detect_pipeline(topics: set[str]) -> Pipeline | None:
    """The built-in style whose position topic the log has, or None."""
    for name in BUILTIN:
        p = load_pipeline(name)
        if p.position.topic in topics and p.heading.topic in topics:
            return p
    return None
