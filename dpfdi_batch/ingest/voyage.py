"""From a raw log to a `Voyage`: every signal in SI on one uniform grid, with a validity mask and the
warnings a user must see. Style `vessel` conversions (WGS-84, degrees, percent, relative wind) happen
here, through `units`, and nowhere else."""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
import polars as pl

from ..errors import LogReadError
from ..logio.reader import RawLog, TopicData
from ..model.dynamics import wrap
from ..model.signals import savgol_filter
from ..model.vessel import Vessel
from ..units import command_to_newton, deg_to_rad_wrapped, geodetic_to_ned, knots_to_mps
from .conventions import apply_conventions
from .fieldpath import resolve_paths
from .pipeline import Pipeline, detect_pipeline
from .resample import SignalQuality, clean, hold, interpolate, invalid_spans

STATE_COLUMNS = ("x_m", "y_m", "psi_rad", "u_mps", "v_mps", "r_radps")
WIND_COLUMNS = ("wind_speed_mps", "wind_from_rad")
SETPOINT_COLUMNS = ("setpoint_x_m", "setpoint_y_m", "setpoint_psi_rad")  # optional: reports only
VELOCITY_SMOOTHING_S = 10.0
MAX_GRID_POINTS = 20_000_000


def thrust_column(name: str) -> str:
    return f"thrust_{name}_n"


def angle_column(name: str) -> str:
    """The commanded direction of thrust of an azimuth thruster, where the log has one (NaN elsewhere)."""
    return f"angle_{name}_rad"


@dataclass(frozen=True)
class Voyage:
    """One log on a uniform grid. `frame` columns: log_time_ns, t_s, the state columns, wind columns, one
    thrust column per thruster (N) and `valid` (False where a gap, bad value or missing topic affects it)."""

    path: Path
    vessel: Vessel
    pipeline: str
    start_ns: int
    rate_hz: float
    frame: pl.DataFrame
    warnings: tuple[str, ...]
    quality: tuple[SignalQuality, ...]
    velocity_source: str

    @property
    def t_s(self) -> np.ndarray:
        return self.frame["t_s"].to_numpy()

    @property
    def dt(self) -> float:
        return 1.0 / self.rate_hz

    @property
    def duration_s(self) -> float:
        return float(self.t_s[-1]) if self.frame.height else 0.0

    @property
    def eta(self) -> np.ndarray:
        return self.frame.select(STATE_COLUMNS[:3]).to_numpy()

    @property
    def nu(self) -> np.ndarray:
        return self.frame.select(STATE_COLUMNS[3:]).to_numpy()

    @property
    def thrust(self) -> np.ndarray:
        return self.frame.select([thrust_column(n) for n in self.vessel.names]).to_numpy()

    @property
    def thrust_angles(self) -> np.ndarray:
        """(n, N) logged direction of thrust (rad) of each azimuth thruster, NaN where the file's angle holds."""
        n = self.frame.height
        return np.column_stack([self.frame[angle_column(nm)].to_numpy() if angle_column(nm) in self.frame.columns
                                else np.full(n, np.nan) for nm in self.vessel.names])

    @property
    def thrust_columns(self) -> np.ndarray | None:
        """(n, 3, N) thruster configuration per sample where azimuth angles were logged, else None (the file's T)."""
        angles = self.thrust_angles
        return self.vessel.columns_at(angles) if np.isfinite(angles).any() else None

    @property
    def wind_ne(self) -> np.ndarray:
        """Earth-frame wind velocity (north, east) in m/s, the direction it blows towards."""
        s, d = self.frame["wind_speed_mps"].to_numpy(), self.frame["wind_from_rad"].to_numpy()
        return np.column_stack([s * np.cos(d + np.pi), s * np.sin(d + np.pi)])

    @property
    def valid(self) -> np.ndarray:
        return self.frame["valid"].to_numpy()

    @property
    def setpoint(self) -> np.ndarray | None:
        """(n, 3) DP setpoint (x, y, psi) where the log has one, else None."""
        if SETPOINT_COLUMNS[0] not in self.frame.columns:
            return None
        return self.frame.select(SETPOINT_COLUMNS).to_numpy()


def _topic(raw: RawLog, topic: str, fields: list[str], pipeline: Pipeline, array: bool = False) -> TopicData:
    """The topic's data with `fields` checked: present, numbers (`array`: arrays of numbers, as a thrust array);
    an array where a number is meant, or the reverse, is an error that says how to map it."""
    if topic in raw.undecodable:
        raise LogReadError(f"{raw.path}: topic {topic} (needed by pipeline {pipeline.name}) could not be decoded: "
                           f"{raw.undecodable[topic]}")
    if topic not in raw.topics or raw.topics[topic].count == 0:
        raise LogReadError(f"{raw.path}: missing topic {topic} (needed by pipeline {pipeline.name}); "
                           f"the log has: {raw.topic_list()}")
    td = raw.topics[topic]  # its bracketed paths resolved already (resolve_paths, before the conventions)
    for f in fields:
        if f not in td.frame.columns:
            raise LogReadError(f"{raw.path}: topic {topic} (schema {td.schema_name or 'unnamed'}) has no field "
                               f"{f!r}{td.left_out_note(f)}; its fields are {td.frame.columns}")
    for f in fields:
        dtype = td.frame[f].dtype
        if array and not isinstance(dtype, pl.List):
            raise LogReadError(f"{raw.path}: topic {topic} field {f!r} is {dtype}, not an array of thrusts (one "
                               "entry per thruster); a topic per thruster is layout = \"per_thruster\"")
        if not array and isinstance(dtype, pl.List):
            raise LogReadError(f"{raw.path}: topic {topic} field {f!r} is an array ({dtype}), where one number is "
                               f"meant: map one element of it as \"{f}[i]\" (from 0)")
        if not array and dtype not in (pl.Float64, pl.Float32, pl.Int64, pl.Int32):
            raise LogReadError(f"{raw.path}: topic {topic} field {f!r} is {dtype}, not a number")
    return td


def _numeric(frame: pl.DataFrame, fields: list[str]) -> pl.DataFrame:
    return frame.with_columns([pl.col(f).cast(pl.Float64) for f in fields])


def _derive_velocity(t: np.ndarray, x, y, psi, valid, dt: float):
    """Body-frame velocity from pose by Savitzky-Golay differentiation (window VELOCITY_SMOOTHING_S)."""
    win = max(5, int(round(VELOCITY_SMOOTHING_S / dt)) | 1)
    idx = np.arange(len(t))
    ok = valid & np.isfinite(x) & np.isfinite(y) & np.isfinite(psi)
    if ok.sum() < win:
        return np.full((3, len(t)), np.nan)
    fill = lambda a: np.interp(idx, idx[ok], a[ok])  # noqa: E731
    xd = savgol_filter(fill(x), win, 2, deriv=1, delta=dt)
    yd = savgol_filter(fill(y), win, 2, deriv=1, delta=dt)
    rd = savgol_filter(np.unwrap(fill(psi)), win, 2, deriv=1, delta=dt)
    c, s = np.cos(psi), np.sin(psi)
    return np.stack([c * xd + s * yd, -s * xd + c * yd, rd])


def build_voyage(raw: RawLog, vessel: Vessel, pipeline: Pipeline | None = None, rate_hz: float | None = None,
                 max_gap_s: float | None = None) -> Voyage:
    """Resample a raw log onto the pipeline's grid (`rate_hz`, `max_gap_s` given: a processing pipeline's, instead
    of the mapping's) and convert it to SI; raises LogReadError when the log cannot be analysed at all."""
    pipeline = _usable_pipeline(raw, vessel, pipeline, rate_hz, max_gap_s)
    raw = resolve_paths(raw, pipeline.fields_by_topic(set(raw.topics)))
    raw, pipeline = apply_conventions(raw, pipeline)
    rs = _Resampler.over(raw, pipeline)
    cols = {**_position(rs), **_heading(rs)}
    velocity, velocity_source = _velocity(rs, cols)
    cols.update(velocity)
    thrust, angles = _thrust(rs, vessel)
    cols.update(thrust)
    cols.update(_wind(rs, cols))
    valid, impossible = _validity(rs, cols, vessel)
    cols.update(_setpoint(rs))
    frame = _frame(rs, cols, angles, valid, vessel)
    if not valid.any():
        raise LogReadError(f"{raw.path}: no stretch of the log has every needed signal at once (all gap)")
    warnings = [*raw.warnings, *impossible, *quality_warnings(rs.qualities), *_coverage_warnings(rs.t_s, valid)]
    return Voyage(raw.path, vessel, pipeline.name, rs.start_ns, pipeline.rate_hz, frame, tuple(warnings),
                  tuple(rs.qualities), velocity_source)


def _usable_pipeline(raw: RawLog, vessel: Vessel, pipeline: Pipeline | None, rate_hz: float | None,
                     max_gap_s: float | None) -> Pipeline:
    """The pipeline to read the log with (the given one, else the log's built-in style), its grid overridden
    where asked; an error when there is none or when more than one topic it needs cannot be used."""
    pipeline = pipeline or detect_pipeline(raw.seen_topics)
    if pipeline is None:
        raise LogReadError(f"{raw.path}: cannot tell the log style: it has neither /vessel/pose (osc) nor "
                           f"/gnss/fix with /gyro/heading (vessel); pass --pipeline FILE to map its topics. "
                           f"Topics: {raw.topic_list()}")
    if rate_hz is not None or max_gap_s is not None:
        pipeline = replace(pipeline, rate_hz=rate_hz or pipeline.rate_hz, max_gap_s=max_gap_s or pipeline.max_gap_s)
    unusable = {t: raw.undecodable.get(t, "missing") for t in pipeline.required_topics(vessel.names)
                if t in raw.undecodable or t not in raw.topics or not raw.topics[t].count}
    if len(unusable) > 1:  # name them all at once; one alone gets its own message when it is read
        raise LogReadError(f"{raw.path}: {len(unusable)} topics that pipeline {pipeline.name} needs cannot be used: "
                           + "; ".join(f"{t} ({why})" for t, why in unusable.items())
                           + f". The log has: {raw.topic_list()}")
    return pipeline


@dataclass
class _Resampler:
    """The grid of one log and what resampling onto it has found so far: each topic's quality, and the validity
    mask of each signal that the analysis needs (`masks`; a signal for reports only adds none)."""

    raw: RawLog
    pipeline: Pipeline
    grid: np.ndarray
    gap_ns: int
    qualities: list[SignalQuality] = field(default_factory=list)
    masks: list[np.ndarray] = field(default_factory=list)

    @classmethod
    def over(cls, raw: RawLog, pipeline: Pipeline) -> _Resampler:
        step_ns = int(round(1e9 / pipeline.rate_hz))
        n = (raw.end_ns - raw.start_ns) // step_ns + 1
        if n > MAX_GRID_POINTS:
            raise LogReadError(f"{raw.path}: log spans {(raw.end_ns - raw.start_ns) / 1e9:.0f} s, too long for one "
                               f"grid at {pipeline.rate_hz:g} Hz (a clock jump?)")
        grid = raw.start_ns + np.arange(n, dtype=np.int64) * step_ns
        return cls(raw, pipeline, grid, int(pipeline.max_gap_s * 1e9))

    @property
    def start_ns(self) -> int:
        return int(self.raw.start_ns)

    @property
    def t_s(self) -> np.ndarray:
        return (self.grid - self.raw.start_ns) / 1e9

    def has(self, topic: str) -> bool:
        return topic in self.raw.topics and bool(self.raw.topics[topic].count)

    def cleaned(self, topic: str, fields: list[str]) -> pl.DataFrame:
        """The topic's `fields` as numbers, sorted, without duplicates or non-finite rows (its quality noted)."""
        td = _topic(self.raw, topic, fields, self.pipeline)
        return self.cleaned_frame(topic, td.log_time_ns, _numeric(td.frame, fields), fields)

    def cleaned_frame(self, topic: str, log_time_ns: np.ndarray, frame: pl.DataFrame,
                      fields: list[str]) -> pl.DataFrame:
        df, q = clean(topic, log_time_ns, frame, fields, self.gap_ns)
        self.qualities.append(q)
        return df

    def interpolated(self, df: pl.DataFrame, fields: list[str], unwrap: tuple[str, ...] = ()) -> dict[str, np.ndarray]:
        """A measured signal on the grid, linear between samples; its validity joins the masks."""
        v, ok = interpolate(self.grid, df, fields, self.gap_ns, unwrap=unwrap)
        self.masks.append(ok)
        return v

    def held(self, df: pl.DataFrame, fields: list[str]) -> dict[str, np.ndarray]:
        """A command on the grid, each value held until the next; its validity joins the masks."""
        v, ok = hold(self.grid, df, fields, self.gap_ns)
        self.masks.append(ok)
        return v


def _position(rs: _Resampler) -> dict[str, np.ndarray]:
    """North and east (m) from the first position sample; a geodetic position is projected there."""
    pos = rs.pipeline.position
    df = rs.cleaned(pos.topic, [pos.first, pos.second])
    if pos.frame == "geodetic":
        north, east = geodetic_to_ned(df[pos.first].to_numpy(), df[pos.second].to_numpy(),
                                      float(df[pos.first][0]), float(df[pos.second][0]))
        df = df.with_columns(pl.Series(pos.first, north), pl.Series(pos.second, east))
    v = rs.interpolated(df, [pos.first, pos.second])
    return {"x_m": v[pos.first], "y_m": v[pos.second]}


def _heading(rs: _Resampler) -> dict[str, np.ndarray]:
    """Heading (rad, wrapped), interpolated through its unwrapped form."""
    hd = rs.pipeline.heading
    df = rs.cleaned(hd.topic, [hd.field])
    psi = df[hd.field].to_numpy()
    df = df.with_columns(pl.Series(hd.field, deg_to_rad_wrapped(psi) if hd.unit == "deg" else wrap(psi)))
    return {"psi_rad": rs.interpolated(df, [hd.field], unwrap=(hd.field,))[hd.field]}


def _velocity(rs: _Resampler, pose: dict[str, np.ndarray]) -> tuple[dict[str, np.ndarray], str]:
    """Body-frame velocity as logged where the mapping has a velocity topic, else derived from the pose; and
    which of the two it is."""
    vm = rs.pipeline.velocity
    if vm is not None and rs.has(vm.topic):
        v = rs.interpolated(rs.cleaned(vm.topic, [vm.u, vm.v, vm.r]), [vm.u, vm.v, vm.r])
        return {"u_mps": v[vm.u], "v_mps": v[vm.v], "r_radps": v[vm.r]}, f"logged ({vm.topic})"
    pose_ok = np.logical_and.reduce(rs.masks)
    u, v, r = _derive_velocity(rs.t_s, pose["x_m"], pose["y_m"], pose["psi_rad"], pose_ok, 1.0 / rs.pipeline.rate_hz)
    return {"u_mps": u, "v_mps": v, "r_radps": r}, "derived from pose"


Angles = dict[str, tuple[np.ndarray, np.ndarray]]  # azimuth thruster -> (log times, logged angles)


def _thrust(rs: _Resampler, vessel: Vessel) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """Each thruster's command (N) held on the grid, and each logged azimuth angle (rad) held the same way."""
    if rs.pipeline.thrust.layout == "array":
        commands, angles = _thrust_array(rs, vessel)
    else:
        commands, angles = _thrust_per_topic(rs, vessel)
    return commands, _held_angles(rs, angles)


def _thrust_array(rs: _Resampler, vessel: Vessel) -> tuple[dict[str, np.ndarray], Angles]:
    """Commands from one topic whose field is an array with an entry per thruster, in the vessel file's order."""
    th, names, raw = rs.pipeline.thrust, vessel.names, rs.raw
    td = _topic(raw, th.topic, [th.field], rs.pipeline, array=True)
    lengths = td.frame[th.field].list.len()
    wrong = lengths.filter(lengths != len(names))
    if len(wrong):
        raise LogReadError(f"{raw.path}: topic {th.topic} has thrust arrays of length {wrong[0]}, but vessel "
                           f"{vessel.name} ({vessel.source}) has {len(names)} thrusters; wrong vessel file?")
    fields = [thrust_column(nm) for nm in names]
    # an entry that is not a number ("n/a", null) becomes null and is counted and dropped by clean()
    wide = td.frame.select([pl.col(th.field).list.get(i).cast(pl.Float64, strict=False).alias(f)
                            for i, f in enumerate(fields)])
    v = rs.held(rs.cleaned_frame(th.topic, td.log_time_ns, wide, fields), fields)
    commands = {f: command_to_newton(v[f], th.unit, vessel.thrusters[j].max_thrust_n) for j, f in enumerate(fields)}
    angles: Angles = {}
    if th.angle and th.angle in td.frame.columns and isinstance(td.frame[th.angle].dtype, pl.List):
        for j, thr in enumerate(vessel.thrusters):
            if thr.kind == "azimuth":
                a = td.frame[th.angle].list.get(j, null_on_oob=True).cast(pl.Float64, strict=False)
                angles[thr.name] = (td.log_time_ns, a.to_numpy())
    return commands, angles


def _thrust_per_topic(rs: _Resampler, vessel: Vessel) -> tuple[dict[str, np.ndarray], Angles]:
    """Commands from a topic per thruster (the mapping's topic with {name} filled in)."""
    th = rs.pipeline.thrust
    commands: dict[str, np.ndarray] = {}
    angles: Angles = {}
    for thr in vessel.thrusters:
        topic = th.topic.format(name=thr.name)
        v = rs.held(rs.cleaned(topic, [th.field]), [th.field])
        commands[thrust_column(thr.name)] = command_to_newton(v[th.field], th.unit, thr.max_thrust_n)
        td = rs.raw.topics.get(topic)
        if thr.kind == "azimuth" and th.angle and td is not None and th.angle in td.frame.columns:
            angles[thr.name] = (td.log_time_ns, td.frame[th.angle].cast(pl.Float64, strict=False).to_numpy())
    return commands, angles


def _held_angles(rs: _Resampler, angles: Angles) -> dict[str, np.ndarray]:
    """Logged azimuth angles (rad) held like the commands. Not part of validity: where no logged angle holds,
    the vessel file's angle does."""
    out: dict[str, np.ndarray] = {}
    unit = rs.pipeline.thrust.angle_unit
    for name, (t_ns, a) in angles.items():
        ok_a = np.isfinite(a)
        if ok_a.any():
            rad = np.deg2rad(a[ok_a]) if unit == "deg" else a[ok_a]
            df = pl.DataFrame({"log_time_ns": t_ns[ok_a], "a": rad}).sort("log_time_ns")
            out[angle_column(name)] = hold(rs.grid, df, ["a"], rs.gap_ns)[0]["a"]
    return out


def _wind(rs: _Resampler, state: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """True wind speed (m/s) and the direction it comes from (rad, earth frame); a wind measured relative to the
    moving hull has the vessel's own velocity added back."""
    wd = rs.pipeline.wind
    df = rs.cleaned(wd.topic, [wd.speed, wd.angle])
    speed = df[wd.speed].to_numpy()
    speed = knots_to_mps(speed) if wd.speed_unit == "kn" else speed
    angle = deg_to_rad_wrapped(df[wd.angle].to_numpy()) if wd.angle_unit == "deg" else df[wd.angle].to_numpy()
    # Interpolate the air velocity (towards which it blows) as components, never the angle itself.
    df = df.with_columns(pl.Series("_a", -speed * np.cos(angle)), pl.Series("_b", -speed * np.sin(angle)))
    v = rs.interpolated(df, ["_a", "_b"])
    a, b = v["_a"], v["_b"]
    if wd.reference == "relative":
        # relative air velocity in the body frame plus the vessel's own velocity, rotated to the earth frame
        bu, bv = a + state["u_mps"], b + state["v_mps"]
        c, s = np.cos(state["psi_rad"]), np.sin(state["psi_rad"])
        a, b = c * bu - s * bv, s * bu + c * bv
    return {"wind_speed_mps": np.hypot(a, b), "wind_from_rad": np.arctan2(-b, -a)}


def _validity(rs: _Resampler, cols: dict[str, np.ndarray], vessel: Vessel) -> tuple[np.ndarray, list[str]]:
    """Where every needed signal holds a finite, possible value; and a warning for the impossible ones."""
    valid = np.logical_and.reduce(rs.masks)
    for c in cols.values():
        valid &= np.isfinite(c)
    impossible, why = implausible(cols, vessel, valid)
    if not impossible.any():
        return valid, []
    return valid & ~impossible, [f"{int(impossible.sum())} grid samples hold physically impossible values ({why}); "
                                 "marked unusable, never fed to the model"]


def _setpoint(rs: _Resampler) -> dict[str, np.ndarray]:
    """The DP setpoint (m, m, rad) held for ever from each value, where the log has one; for reports only."""
    sm = rs.pipeline.setpoint
    if sm is None or not rs.has(sm.topic):
        return {}
    fields = [sm.north, sm.east, sm.heading]
    v, _ok = hold(rs.grid, rs.cleaned(sm.topic, fields), fields, np.iinfo(np.int64).max // 2)
    heading = v[sm.heading]
    return {"setpoint_x_m": v[sm.north], "setpoint_y_m": v[sm.east],
            "setpoint_psi_rad": deg_to_rad_wrapped(heading) if sm.unit == "deg" else wrap(heading)}


def _frame(rs: _Resampler, cols: dict[str, np.ndarray], angles: dict[str, np.ndarray], valid: np.ndarray,
           vessel: Vessel) -> pl.DataFrame:
    """The voyage's columns in their fixed order (see `Voyage`)."""
    return pl.DataFrame({"log_time_ns": rs.grid, "t_s": rs.t_s, **{k: cols[k] for k in STATE_COLUMNS},
                         **{k: cols[k] for k in WIND_COLUMNS},
                         **{thrust_column(nm): cols[thrust_column(nm)] for nm in vessel.names},
                         **angles,
                         "valid": valid,
                         **{k: cols[k] for k in SETPOINT_COLUMNS if k in cols}})


def _coverage_warnings(t_s: np.ndarray, valid: np.ndarray) -> list[str]:
    bad = 1.0 - valid.mean()
    if bad <= 0.001:
        return []
    spans = invalid_spans(t_s, valid)
    return [f"{bad:.1%} of the {t_s[-1]:.0f} s log is unusable (gaps or bad values) in {len(spans)} span(s); "
            "analysis skips them"]


MAX_RADIUS_M = 100e3  # from the median position of the log: beyond any DP footprint, even with a transit in it
MAX_SPEED_MPS = 20.0
MAX_YAW_RATE_RADPS = 0.5
MAX_THRUST_OF_RATING = 3.0
MAX_WIND_MPS = 100.0


def implausible(cols: dict[str, np.ndarray], vessel: Vessel, valid: np.ndarray) -> tuple[np.ndarray, str]:
    """Samples no vessel can produce (a pose at 1e300 m, a thrust of ten ratings), and what they were."""
    n = len(valid)
    out, why = np.zeros(n, dtype=bool), []
    with np.errstate(invalid="ignore", over="ignore"):
        x, y = cols["x_m"], cols["y_m"]
        ok = valid & np.isfinite(x) & np.isfinite(y)
        if ok.any():
            far = np.hypot(x - np.median(x[ok]), y - np.median(y[ok])) > MAX_RADIUS_M
            if far.any():
                out |= far
                why.append(f"positions over {MAX_RADIUS_M / 1e3:.0f} km from the log's median position")
        fast = (np.abs(cols["u_mps"]) > MAX_SPEED_MPS) | (np.abs(cols["v_mps"]) > MAX_SPEED_MPS)
        fast |= np.abs(cols["r_radps"]) > MAX_YAW_RATE_RADPS
        if fast.any():
            out |= fast
            why.append(f"speeds over {MAX_SPEED_MPS:g} m/s or yaw rates over {MAX_YAW_RATE_RADPS:g} rad/s")
        strong = np.zeros(n, dtype=bool)
        for thr in vessel.thrusters:
            strong |= np.abs(cols[thrust_column(thr.name)]) > MAX_THRUST_OF_RATING * thr.max_thrust_n
        if strong.any():
            out |= strong
            why.append(f"thrust over {MAX_THRUST_OF_RATING:g} times a thruster's rating")
        gale = cols["wind_speed_mps"] > MAX_WIND_MPS
        if gale.any():
            out |= gale
            why.append(f"wind over {MAX_WIND_MPS:g} m/s")
    return out, "; ".join(why)


def quality_warnings(qualities: list[SignalQuality]) -> list[str]:
    """One readable line per problem found while cleaning a topic."""
    out = []
    seen = set()
    for q in qualities:
        if q.topic in seen:
            continue
        seen.add(q.topic)
        if q.out_of_order:
            out.append(f"{q.topic}: time goes backwards {q.out_of_order} time(s) (largest jump back "
                       f"{q.largest_backward_jump_s:.3f} s); samples were sorted by log time")
        if q.duplicates > max(2, 0.01 * q.count):
            out.append(f"{q.topic}: {q.duplicates} duplicate messages dropped")
        if q.non_finite:
            out.append(f"{q.topic}: {q.non_finite} messages with NaN, null or infinite values dropped")
        if q.gaps:
            total = sum(b - a for a, b in q.gaps) / 1e9
            out.append(f"{q.topic}: {len(q.gaps)} gap(s) longer than the allowed maximum, {total:.1f} s in all")
    return out
