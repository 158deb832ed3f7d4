"""From a raw log to a `Voyage`: every signal in SI on one uniform grid, with a validity mask and the
warnings a user must see. Style `vessel` conversions (WGS-84, degrees, percent, relative wind) happen
here, through `units`, and nowhere else."""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import polars as pl
from scipy.signal import savgol_filter

from ..errors import LogReadError
from ..logio.reader import RawLog, TopicData
from ..model.dynamics import wrap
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
    pipeline = pipeline or detect_pipeline(raw.seen_topics)
    if pipeline is None:
        raise LogReadError(f"{raw.path}: cannot tell the log style: it has neither /vessel/pose (osc) nor "
                           f"/gnss/fix with /gyro/heading (vessel); pass --pipeline FILE to map its topics. "
                           f"Topics: {raw.topic_list()}")
    if rate_hz is not None or max_gap_s is not None:
        pipeline = replace(pipeline, rate_hz=rate_hz or pipeline.rate_hz, max_gap_s=max_gap_s or pipeline.max_gap_s)
    unusable = {t: raw.undecodable.get(t, "missing") for t in pipeline.required_topics(vessel.names)
                if t in raw.undecodable or t not in raw.topics or not raw.topics[t].count}
    if len(unusable) > 1:  # name them all at once; one alone gets its own message below
        raise LogReadError(f"{raw.path}: {len(unusable)} topics that pipeline {pipeline.name} needs cannot be used: "
                           + "; ".join(f"{t} ({why})" for t, why in unusable.items())
                           + f". The log has: {raw.topic_list()}")
    raw = resolve_paths(raw, pipeline.fields_by_topic(set(raw.topics)))
    raw, pipeline = apply_conventions(raw, pipeline)
    warnings = list(raw.warnings)
    qualities: list[SignalQuality] = []
    gap_ns = int(pipeline.max_gap_s * 1e9)
    start, end = raw.start_ns, raw.end_ns
    step_ns = int(round(1e9 / pipeline.rate_hz))
    n = (end - start) // step_ns + 1
    if n > MAX_GRID_POINTS:
        raise LogReadError(f"{raw.path}: log spans {(end - start) / 1e9:.0f} s, too long for one grid at "
                           f"{pipeline.rate_hz:g} Hz (a clock jump?)")
    grid = start + np.arange(n, dtype=np.int64) * step_ns
    t_s = (grid - start) / 1e9
    cols: dict[str, np.ndarray] = {}
    masks: list[np.ndarray] = []

    def cleaned(topic: str, fields: list[str]) -> pl.DataFrame:
        td = _topic(raw, topic, fields, pipeline)
        df, q = clean(topic, td.log_time_ns, _numeric(td.frame, fields), fields, gap_ns)
        qualities.append(q)
        return df

    pos, hd, th, wd = pipeline.position, pipeline.heading, pipeline.thrust, pipeline.wind
    df = cleaned(pos.topic, [pos.first, pos.second])
    if pos.frame == "geodetic":
        north, east = geodetic_to_ned(df[pos.first].to_numpy(), df[pos.second].to_numpy(),
                                      float(df[pos.first][0]), float(df[pos.second][0]))
        df = df.with_columns(pl.Series(pos.first, north), pl.Series(pos.second, east))
    v, ok = interpolate(grid, df, [pos.first, pos.second], gap_ns)
    cols["x_m"], cols["y_m"] = v[pos.first], v[pos.second]
    masks.append(ok)

    df = cleaned(hd.topic, [hd.field])
    psi = df[hd.field].to_numpy()
    df = df.with_columns(pl.Series(hd.field, deg_to_rad_wrapped(psi) if hd.unit == "deg" else wrap(psi)))
    v, ok = interpolate(grid, df, [hd.field], gap_ns, unwrap=(hd.field,))
    cols["psi_rad"] = v[hd.field]
    masks.append(ok)

    velocity_source = "derived from pose"
    vm = pipeline.velocity
    if vm is not None and vm.topic in raw.topics and raw.topics[vm.topic].count:
        df = cleaned(vm.topic, [vm.u, vm.v, vm.r])
        v, ok = interpolate(grid, df, [vm.u, vm.v, vm.r], gap_ns)
        cols["u_mps"], cols["v_mps"], cols["r_radps"] = v[vm.u], v[vm.v], v[vm.r]
        masks.append(ok)
        velocity_source = f"logged ({vm.topic})"
    else:
        pose_ok = np.logical_and.reduce(masks)
        cols["u_mps"], cols["v_mps"], cols["r_radps"] = _derive_velocity(
            t_s, cols["x_m"], cols["y_m"], cols["psi_rad"], pose_ok, 1.0 / pipeline.rate_hz)

    names = vessel.names
    angles: dict[str, tuple[np.ndarray, np.ndarray]] = {}  # azimuth thruster -> (log times, logged angles)
    if th.layout == "array":
        td = _topic(raw, th.topic, [th.field], pipeline, array=True)
        lengths = td.frame[th.field].list.len()
        wrong = lengths.filter(lengths != len(names))
        if len(wrong):
            raise LogReadError(f"{raw.path}: topic {th.topic} has thrust arrays of length {wrong[0]}, but vessel "
                               f"{vessel.name} ({vessel.source}) has {len(names)} thrusters; wrong vessel file?")
        fields = [thrust_column(nm) for nm in names]
        # an entry that is not a number ("n/a", null) becomes null and is counted and dropped by clean()
        wide = td.frame.select([pl.col(th.field).list.get(i).cast(pl.Float64, strict=False).alias(f)
                                for i, f in enumerate(fields)])
        df, q = clean(th.topic, td.log_time_ns, wide, fields, gap_ns)
        qualities.append(q)
        v, ok = hold(grid, df, fields, gap_ns)
        masks.append(ok)
        for j, f in enumerate(fields):
            cols[f] = command_to_newton(v[f], th.unit, vessel.thrusters[j].max_thrust_n)
        if th.angle and th.angle in td.frame.columns and isinstance(td.frame[th.angle].dtype, pl.List):
            for j, thr in enumerate(vessel.thrusters):
                if thr.kind == "azimuth":
                    a = td.frame[th.angle].list.get(j, null_on_oob=True).cast(pl.Float64, strict=False)
                    angles[thr.name] = (td.log_time_ns, a.to_numpy())
    else:
        for thr in vessel.thrusters:
            topic = th.topic.format(name=thr.name)
            df = cleaned(topic, [th.field])
            v, ok = hold(grid, df, [th.field], gap_ns)
            masks.append(ok)
            cols[thrust_column(thr.name)] = command_to_newton(v[th.field], th.unit, thr.max_thrust_n)
            td = raw.topics.get(topic)
            if thr.kind == "azimuth" and th.angle and td is not None and th.angle in td.frame.columns:
                angles[thr.name] = (td.log_time_ns, td.frame[th.angle].cast(pl.Float64, strict=False).to_numpy())

    angle_cols: dict[str, np.ndarray] = {}  # not part of validity: where no angle holds, the file's angle does
    for name, (t_ns, a) in angles.items():  # held like the commands
        ok_a = np.isfinite(a)
        if ok_a.any():
            rad = np.deg2rad(a[ok_a]) if th.angle_unit == "deg" else a[ok_a]
            held, _ok = hold(grid, pl.DataFrame({"log_time_ns": t_ns[ok_a], "a": rad}).sort("log_time_ns"), ["a"],
                             gap_ns)
            angle_cols[angle_column(name)] = held["a"]

    df = cleaned(wd.topic, [wd.speed, wd.angle])
    speed = df[wd.speed].to_numpy()
    speed = knots_to_mps(speed) if wd.speed_unit == "kn" else speed
    angle = deg_to_rad_wrapped(df[wd.angle].to_numpy()) if wd.angle_unit == "deg" else df[wd.angle].to_numpy()
    # Interpolate the air velocity (towards which it blows) as components, never the angle itself.
    df = df.with_columns(pl.Series("_a", -speed * np.cos(angle)), pl.Series("_b", -speed * np.sin(angle)))
    v, ok = interpolate(grid, df, ["_a", "_b"], gap_ns)
    masks.append(ok)
    a, b = v["_a"], v["_b"]
    if wd.reference == "relative":
        # relative air velocity in the body frame plus the vessel's own velocity, rotated to the earth frame
        bu, bv = a + cols["u_mps"], b + cols["v_mps"]
        c, s = np.cos(cols["psi_rad"]), np.sin(cols["psi_rad"])
        a, b = c * bu - s * bv, s * bu + c * bv
    cols["wind_speed_mps"] = np.hypot(a, b)
    cols["wind_from_rad"] = np.arctan2(-b, -a)

    valid = np.logical_and.reduce(masks)
    for c_ in cols.values():
        valid &= np.isfinite(c_)
    impossible, why = implausible(cols, vessel, valid)
    if impossible.any():
        valid &= ~impossible
        warnings.append(f"{int(impossible.sum())} grid samples hold physically impossible values ({why}); marked "
                        "unusable, never fed to the model")
    sm = pipeline.setpoint
    if sm is not None and sm.topic in raw.topics and raw.topics[sm.topic].count:
        df = cleaned(sm.topic, [sm.north, sm.east, sm.heading])
        v, _ok = hold(grid, df, [sm.north, sm.east, sm.heading], np.iinfo(np.int64).max // 2)
        heading = v[sm.heading]
        cols.update({"setpoint_x_m": v[sm.north], "setpoint_y_m": v[sm.east],
                     "setpoint_psi_rad": deg_to_rad_wrapped(heading) if sm.unit == "deg" else wrap(heading)})
    frame = pl.DataFrame({"log_time_ns": grid, "t_s": t_s, **{k: cols[k] for k in STATE_COLUMNS},
                          **{k: cols[k] for k in WIND_COLUMNS},
                          **{thrust_column(nm): cols[thrust_column(nm)] for nm in names},
                          **angle_cols,
                          "valid": valid,
                          **{k: cols[k] for k in SETPOINT_COLUMNS if k in cols}})
    warnings += quality_warnings(qualities)
    if not valid.any():
        raise LogReadError(f"{raw.path}: no stretch of the log has every needed signal at once (all gap)")
    bad = 1.0 - valid.mean()
    if bad > 0.001:
        spans = invalid_spans(t_s, valid)
        warnings.append(f"{bad:.1%} of the {t_s[-1]:.0f} s log is unusable (gaps or bad values) in "
                        f"{len(spans)} span(s); analysis skips them")
    return Voyage(raw.path, vessel, pipeline.name, start, pipeline.rate_hz, frame, tuple(warnings),
                  tuple(qualities), velocity_source)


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
