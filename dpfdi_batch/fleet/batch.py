"""A nightly run over many logs: each analysed on its own, so one bad log never stops the batch, and an index of
every result (JSON and a self-contained HTML page) written last."""

from __future__ import annotations

import json
import multiprocessing
import os
import stat
import time
from collections.abc import Callable, Iterable
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import asdict, dataclass
from pathlib import Path

from .. import __version__
from ..errors import DpfdiError
from ..logio.writer import write_bytes_atomic
from ..report.culprit import short_culprit
from ..safetext import file_name, for_html

INDEX_FORMAT = "dpfdi.batch/1"


@dataclass(frozen=True)
class BatchJob:
    """One log to analyse and where its outputs go; everything else is the same for the whole batch."""

    log: Path
    out_dir: Path
    vessel: Path | None
    method: str
    pipeline: str | None
    report: bool
    annotated: bool
    wind_store: Path | None
    command: str
    vessels: Path | None = None  # a folder of vessel files, each log's picked by `vessels.vessel_for`
    time_limit_s: float | None = None  # a log's analysis is stopped after this long and recorded as an error
    relative: str = ""  # the log's path below the batch's inputs (what a vessels.toml pattern matches)
    processing: str | None = None  # the processing pipeline (name or file); None: the one of `method`

    def vessel_file(self) -> Path | None:
        """The vessel file given for the batch, else the one `--vessels` resolves for this log (DpfdiError if
        none), else None (the log's attachment, then the paper's vessel, as for `analyze`)."""
        if self.vessel is not None or self.vessels is None:
            return self.vessel
        from .vessels import vessel_for

        return vessel_for(self.log, self.vessels, self.relative)[0]


@dataclass(frozen=True)
class BatchItem:
    """What became of one log: `status` is ok, degraded or error; paths relative to the batch's out folder."""

    log: str
    status: str
    summary: str | None
    report: str | None
    vessel: str | None
    duration_s: float | None
    episodes: list[dict]
    warnings: list[str]
    error: str | None
    seconds: float
    start_ns: int | None = None
    tool_version: str | None = None
    skipped: bool = False  # up to date from an earlier run: not analysed again
    health: dict | None = None  # the summary's thruster_health
    baseline: dict | None = None  # the summary's thruster_health_baseline
    transients: tuple[dict, ...] = ()  # the summary's shorter alarms (over within the least episode length)
    reserve: dict | None = None  # the summary's station-keeping reserve over the log (contract 1.2)


def _not_a_log(p: Path) -> str | None:
    """Why `p` cannot be read as a log without blocking or failing (a FIFO would block an open), or None."""
    try:
        st = p.stat()  # follows symlinks: a broken or looping one raises
    except OSError as err:
        kind = "a broken or looping symlink" if p.is_symlink() else "missing"
        return f"{kind} ({err.strerror or err})"
    if stat.S_ISFIFO(st.st_mode):
        return "a FIFO, not a file"
    if stat.S_ISCHR(st.st_mode) or stat.S_ISBLK(st.st_mode):
        return "a device, not a file"
    if stat.S_ISSOCK(st.st_mode):
        return "a socket, not a file"
    if stat.S_ISDIR(st.st_mode):
        return None
    return None if stat.S_ISREG(st.st_mode) else "not a regular file"


def find_logs(inputs: Iterable[Path]) -> tuple[list[Path], list[tuple[str, str]]]:
    """MCAP files named on the command line, and every *.mcap below the folders named (annotated copies that an
    earlier run wrote are left out); sorted, each once. Also what was passed over and why: FIFOs, devices,
    sockets, broken or looping symlinks and missing paths, each a warning rather than a stop."""
    found: set[Path] = set()
    skipped: list[tuple[str, str]] = []
    for p in map(Path, inputs):
        why = _not_a_log(p)
        if why is None and p.is_dir():
            for q in p.rglob("*.mcap"):
                if q.name.endswith(".annotated.mcap"):
                    continue
                why_q = _not_a_log(q)
                if why_q is None and not q.is_dir():
                    found.add(q)
                elif why_q is not None:
                    skipped.append((str(q), why_q))
        elif why is None:
            found.add(p)
        else:
            skipped.append((str(p), why))
    return sorted(found, key=lambda q: str(q)), sorted(skipped)


def error_item(log: str, message: str, seconds: float = 0.0) -> BatchItem:
    """The index entry of a log that could not be analysed."""
    return BatchItem(str(log), "error", None, None, None, None, [], [], message, seconds)


def plan(logs: list[Path], out: Path, **common) -> list[BatchJob]:
    """Outputs mirror the logs' folders below their common parent, so two logs with one name never collide. The
    processing pipeline is read here, once (a bad one stops the batch before any log): `report` None takes its
    choice, `annotated` None is no (a nightly batch does not copy every log unless asked)."""
    from ..runner import resolve_processing

    proc = resolve_processing(common.get("method", "default"), common.get("processing"))
    if common.get("report") is None:
        common["report"] = proc.outputs.report
    if common.get("annotated") is None:
        common["annotated"] = False
    parents = [str(p.resolve().parent) for p in logs]
    root = Path(os.path.commonpath(parents)) if parents else Path(".")
    return [BatchJob(p, Path(out) / p.resolve().parent.relative_to(root), **common,
                     relative=str(p.resolve().relative_to(root))) for p in logs]


def _relative(path: Path, out: Path) -> str:
    return str(Path(path).relative_to(out))


def _item(job: BatchJob, summary: dict, summary_path: Path, out: Path, seconds: float, skipped: bool) -> BatchItem:
    report = job.out_dir / f"{job.log.stem}.report.html"
    return BatchItem(str(job.log), summary["status"], _relative(summary_path, out),
                     _relative(report, out) if job.report else None, summary["vessel"], summary["duration_s"],
                     summary["episodes"], summary["warnings"], None, seconds, summary.get("start_ns"),
                     summary.get("tool_version"), skipped, summary.get("thruster_health"),
                     summary.get("thruster_health_baseline"), tuple(summary.get("transients", ())),
                     summary.get("reserve"))


def up_to_date(job: BatchJob, out: Path) -> BatchItem | None:
    """The index entry of a log whose outputs an earlier run left whole, for the same input content (sha256) and
    the same configuration (`runner.configuration_sha256`); None when it must be analysed."""
    from ..logio.reader import file_sha256
    from ..runner import configuration_sha256, resolve_processing

    path = job.out_dir / f"{job.log.stem}.summary.json"
    try:
        summary = json.loads(path.read_text())
        if not isinstance(summary, dict):  # a summary damaged since: analyse the log again
            return None
        proc = resolve_processing(job.method, job.processing)
        if summary.get("configuration_sha256") != configuration_sha256(proc, job.pipeline, job.vessel_file(),
                                                                       job.report, job.annotated):
            return None
        if not all((job.out_dir / name).is_file() for name in summary.get("outputs", [])):
            return None
        if summary.get("input_sha256") != file_sha256(job.log):
            return None
        return _item(job, summary, path, out, 0.0, True)
    except (OSError, ValueError, KeyError, TypeError, AttributeError, DpfdiError):
        return None  # anything odd about the earlier outputs: analyse the log again rather than trust them


class _TimeLimit(BaseException):  # not an Exception: no `except Exception` on the way may swallow it
    """Raised in the worker when a log's analysis runs past its time limit."""


def _over_time(_signum, _frame):
    raise _TimeLimit


def run_job(job: BatchJob, out: Path) -> BatchItem:
    """Analyse one log; any error becomes the item's error message, never an exception. With a time limit the
    analysis is interrupted (SIGALRM, so in a process's main thread: serial runs and the process pool) and its
    staged outputs are dropped."""
    import signal

    t0 = time.perf_counter()
    if not job.time_limit_s:
        return _analyse(job, out, t0)
    previous = signal.signal(signal.SIGALRM, _over_time)
    # re-armed every second after the limit: a library's bare `except:` that swallows one alarm (seen during
    # a worker's first imports) must not let the analysis run on unbounded
    signal.setitimer(signal.ITIMER_REAL, job.time_limit_s, max(1.0, job.time_limit_s / 10))
    try:
        return _analyse(job, out, t0)
    except _TimeLimit:
        signal.setitimer(signal.ITIMER_REAL, 0)  # disarmed first: the clean-up must not be stopped in turn
        from ..outputset import drop_staged

        drop_staged(job.out_dir, job.log.stem)  # the alarm may have come between making a file and removing it
        return error_item(str(job.log), f"{job.log}: stopped after the time limit of {job.time_limit_s:g} s "
                                        "(--time-limit); nothing of it was written", time.perf_counter() - t0)
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


def _analyse(job: BatchJob, out: Path, t0: float) -> BatchItem:
    from ..runner import analyze_file

    def failed(message: str) -> BatchItem:
        return error_item(str(job.log), message, time.perf_counter() - t0)

    try:
        res = analyze_file(job.log, job.out_dir, job.vessel_file(), job.method, job.pipeline, job.report, job.annotated,
                           job.command, job.wind_store, job.processing)
    except DpfdiError as err:
        return failed(str(err))
    except _TimeLimit:
        raise
    except Exception as err:  # a bug must not stop the other logs; it is reported like bad input
        return failed(f"{job.log}: internal error ({type(err).__name__}: {err}); please report it")
    return _item(job, res.summary, res.summary_path, out, time.perf_counter() - t0, False)


def default_workers(n_logs: int, wind_store: Path | None) -> int:
    """Processes a batch uses when not told: one per core this process may run on (no more than there are logs), or
    one with a wind store, so the logs are analysed in name order and each voyage starts from the fits before it."""
    if wind_store is not None:
        return 1
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
    return max(1, min(cores, n_logs))


def run_batch(jobs: list[BatchJob], out: Path, workers: int = 1,
              progress: Callable[[BatchItem], None] | None = None, force: bool = False,
              scheduler: str | None = None) -> list[BatchItem]:
    """Every job, in order with one worker (so a wind store fills voyage by voyage), else in parallel processes
    (with a wind store, the first job alone before the rest, so that a fresh store has its baseline), or on a
    Dask cluster (`scheduler`: "local" for a LocalCluster of `workers` processes, or the address of a
    running scheduler); a job whose outputs are up to date (`up_to_date`) is taken from them unless `force`."""
    kept = {} if force else {i: it for i, job in enumerate(jobs) if (it := up_to_date(job, out)) is not None}
    for it in kept.values():
        if progress:
            progress(it)
    todo = [i for i in range(len(jobs)) if i not in kept]
    done: dict[int, BatchItem] = {}
    if todo and jobs[todo[0]].wind_store is not None and (workers > 1 or scheduler):
        # the first log alone: on a fresh store its fit becomes the baseline the others are measured against
        done.update(_run(jobs, todo[:1], out, 1, progress))
        todo = todo[1:]
    done.update(_run_dask(jobs, todo, out, workers, progress, scheduler) if scheduler and todo else
                _run(jobs, todo, out, workers, progress))
    return [kept[i] if i in kept else done[i] for i in range(len(jobs))]


def _died(job: BatchJob, err: BaseException) -> BatchItem:
    return error_item(str(job.log), f"{job.log}: the worker analysing it died ({type(err).__name__}: {err})")


def _run_dask(jobs: list[BatchJob], todo: list[int], out: Path, workers: int,
              progress: Callable[[BatchItem], None] | None, scheduler: str) -> dict[int, BatchItem]:
    """The same per-log tasks on Dask distributed: logs and outputs must be paths every worker sees."""
    try:
        from dask.distributed import Client, LocalCluster
        from dask.distributed import as_completed as dask_completed
    except ImportError as err:
        raise DpfdiError("--scheduler needs Dask: pip install 'dpfdi-batch[dask]'") from err
    import dask

    cluster = None
    try:
        if scheduler == "local":
            # Dask's nanny sets MALLOC_TRIM_THRESHOLD_ in its workers, which fixes glibc's mmap threshold: every
            # large numpy temporary is then a fresh mapping, and an analysis runs 30-40 % slower
            # (docs/BENCHMARKS.md, fleet rows); unset here, and see the README for workers started by hand
            with dask.config.set({"distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None}):
                cluster = LocalCluster(n_workers=max(1, workers), threads_per_worker=1, processes=True,
                                       host="127.0.0.1", dashboard_address=None)
            client = Client(cluster)
        else:
            client = Client(scheduler, timeout="30s")
    except OSError as err:
        raise DpfdiError(f"cannot reach the Dask scheduler {scheduler!r} ({err})") from err
    items: dict[int, BatchItem] = {}
    try:
        futures = {client.submit(run_job, jobs[i], out, key=f"dpfdi-{i}-{jobs[i].log.name}", pure=False): i
                   for i in todo}
        for fut in dask_completed(list(futures)):
            i = futures[fut]
            try:
                items[i] = fut.result()
            except Exception as err:  # a worker that died or lost the task: that log's error, not the batch's
                items[i] = _died(jobs[i], err)
            if progress:
                progress(items[i])
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    return items


def _run(jobs: list[BatchJob], todo: list[int], out: Path, workers: int,
         progress: Callable[[BatchItem], None] | None) -> dict[int, BatchItem]:
    items: dict[int, BatchItem] = {}
    if workers <= 1 or len(todo) <= 1:
        for i in todo:
            items[i] = run_job(jobs[i], out)
            if progress:
                progress(items[i])
        return items
    # spawn, not fork: polars' thread pool does not survive a fork
    with ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn")) as pool:
        futures = {pool.submit(run_job, jobs[i], out): i for i in todo}
        for fut in as_completed(futures):
            i = futures[fut]
            try:
                items[i] = fut.result()
            except Exception as err:  # a worker that died (killed, out of memory): that log's error, not the batch's
                items[i] = _died(jobs[i], err)
            if progress:
                progress(items[i])
    return items


def exit_status(items: list[BatchItem]) -> int:
    """1 if any log shows a failure, else 2 if any log could not be analysed, else 0."""
    if any(it.episodes for it in items):
        return 1
    return 2 if any(it.status == "error" for it in items) else 0


def episode_text(e: dict) -> str:
    """An episode in a few words: who, from when to when ("bow group from 1515 s to the end")."""
    who = short_culprit(e["thruster"], e["group"])
    end = "to the end" if e["ended_at_s"] is None else f"to {e['ended_at_s']:.0f} s"
    return f"{who} from {e['detected_at_s']:.0f} s {end}"


def _probability_text(e: dict) -> str:
    """What an episode's probability is of: the named thruster's ("bow1 0.91"), else its group's ("bow group
    1.00"), else the likeliest thruster's."""
    if e.get("thruster"):
        return f"{e['thruster']} {e['probabilities'].get(e['thruster'], 0.0):.2f}"
    if e.get("group") and e.get("group_probability") is not None:
        return f"{e['group']} group {e['group_probability']:.2f}"
    name, p = max(e["probabilities"].items(), key=lambda kv: kv[1])
    return f"{name} {p:.2f}"


def worst_first(items: list[BatchItem]) -> list[BatchItem]:
    """Logs with a failure first (most episodes, then the lowest effectiveness), then those that could not be
    analysed, then degraded ones, then the rest; by path within each."""
    def key(it: BatchItem):
        effs = [x["effectiveness"] for x in it.episodes if x.get("effectiveness") is not None]
        rank = 0 if it.episodes else 1 if it.status == "error" else 2 if it.status == "degraded" else 3
        return rank, -len(it.episodes), min(effs, default=1.0), it.log
    return sorted(items, key=key)


def thrusters_in_trouble(items: list[BatchItem]) -> dict[str, dict[str, dict]]:
    """Per vessel, per thruster (or group, where the thruster was not decided): episodes, logs, lowest
    effectiveness seen in this batch."""
    out: dict[str, dict[str, dict]] = {}
    for it in items:
        for x in it.episodes:
            who = short_culprit(x["thruster"], x["group"])
            row = out.setdefault(it.vessel or "unknown vessel", {}).setdefault(who, {"episodes": 0, "logs": [],
                                                                                    "lowest": None})
            row["episodes"] += 1
            if it.log not in row["logs"]:
                row["logs"].append(it.log)
            if x.get("effectiveness") is not None:
                row["lowest"] = x["effectiveness"] if row["lowest"] is None else min(row["lowest"], x["effectiveness"])
    return out


INPUT_TEXT = {"ok": "read whole", "degraded": "degraded (see warnings)", "error": "could not be analysed"}  # a log's
# status as batch.html says it: the input's quality, beside the verdict, never read as the vessel's health
LOW_RESERVE = 1.2  # batch.html lists the voyages whose reserve with the worst single failure fell below this


def lowest_reserve(it: BatchItem) -> tuple[float | None, float | None, str | None]:
    """The log's lowest reserve intact and with the worst single failure, and that failure's thruster."""
    r = it.reserve or {}
    intact, worst = r.get("intact") or {}, r.get("worst_single_failure") or {}
    return intact.get("min"), worst.get("min"), worst.get("thruster")


def _reserve_html(items: list[BatchItem]) -> str:
    """The voyages whose reserve with the worst single thruster lost fell below LOW_RESERVE, lowest first."""
    e = for_html
    low = sorted(((w, it, i, who) for it in items for i, w, who in [lowest_reserve(it)]
                  if w is not None and w < LOW_RESERVE), key=lambda x: (x[0], x[1].log))
    head = f"<h2>Station-keeping reserve below {LOW_RESERVE:g}x</h2>"
    if not low:
        return head + ("<p>None: in every voyage with a reserve the thrusters could have held at least "
                       f"{LOW_RESERVE:g} times the load of the moment with any one of them lost.</p>")
    rows = "".join(f"<tr class='fail'><td>{e(Path(it.log).name)}<br><small>{e(it.log)}</small></td>"
                   f"<td>{e(it.vessel or '')}</td><td>{'' if i is None else f'{i:.2f}x'}</td><td>{w:.2f}x</td>"
                   f"<td>{e(who or '')}</td></tr>" for w, it, i, who in low)
    return (head + "<p>The lowest multiple of the environmental load the thrusters could counter over the voyage "
            "(1 = just enough), intact and with the worst single thruster lost.</p><table><tr><th>log</th>"
            "<th>vessel</th><th>intact</th><th>worst single failure</th><th>thruster lost</th></tr>" + rows
            + "</table>")


def _health_html(trends: list, out: Path | None) -> str:
    """The trend test per vessel and group, and each vessel's history figure embedded (the page stays whole)."""
    import base64

    from .health import DEFAULT_RULE

    e = for_html
    if not trends:
        return ("<h2>Thruster health across voyages</h2><p>No voyage of this batch was measured against a baseline "
                "(run with --wind-store: the vessel's earliest good fit there is its baseline).</p>")
    rows = []
    for t in trends:
        test = (f"{-t.decline:+.0%} over {t.voyages} voyages, p = {t.p_value:.3g}" if t.slope is not None
                else e(t.note))
        latest = "" if t.latest is None else f"{t.latest:.2f}"
        rows.append(f"<tr class='{'fail' if t.flagged else ''}'><td>{e(t.vessel)}</td><td>{e(t.group)} "
                    f"<small>({e(t.thrusters)})</small></td><td>{test}</td><td>{latest}</td>"
                    f"<td>{'getting worse' if t.flagged else 'no'}</td>"
                    f"<td><small>{e(t.baseline_voyage)}</small></td></tr>")
    figures = []
    for vessel in dict.fromkeys(t.vessel for t in trends):
        png = None if out is None else Path(out) / "fleet" / file_name(vessel, "vessel") / "health.png"
        if png is not None and png.is_file():
            data = base64.b64encode(png.read_bytes()).decode()
            figures.append(f"<figure><img alt='thruster health of {e(vessel)} by voyage' style='max-width:100%' "
                           f"src='data:image/png;base64,{data}'><figcaption>{e(vessel)}: "
                           f"fleet/{e(file_name(vessel, 'vessel'))}/health.parquet</figcaption></figure>")
    return ("<h2>Thruster health across voyages</h2>"
            f"<p>Effectiveness of each thruster group against the vessel's baseline voyage; {e(DEFAULT_RULE.text())}."
            "</p><table><tr><th>vessel</th><th>group</th><th>trend (Sen's slope)</th><th>now</th><th>flagged</th>"
            "<th>baseline voyage</th></tr>" + "".join(rows) + "</table>" + "".join(figures))


def index_html(items: list[BatchItem], command: str, started: str, trends: list | None = None,
               out: Path | None = None) -> str:
    """One self-contained page: the thrusters in trouble per vessel, each thruster group's health across voyages
    (`trends`, figures from `out`), then every log, worst first, linking its report and summary; everything read
    from a log is escaped."""
    e = for_html
    n_fail = sum(1 for it in items if it.episodes)
    n_err = sum(1 for it in items if it.status == "error")
    trouble = []
    for vessel, thrusters in sorted(thrusters_in_trouble(items).items()):
        for who, row in sorted(thrusters.items(), key=lambda kv: (-kv[1]["episodes"], kv[0])):
            low = "" if row["lowest"] is None else f"{row['lowest']:.0%}"
            trouble.append(f"<tr><td>{e(vessel)}</td><td>{e(who)}</td><td>{row['episodes']}</td>"
                           f"<td>{len(row['logs'])}</td><td>{low}</td></tr>")
    rows = []
    for it in worst_first(items):
        name = e(Path(it.log).name)
        link = f"<a href='{e(it.report)}'>{name}</a>" if it.report else name
        if it.summary:
            link += f" <small>(<a href='{e(it.summary)}'>summary</a>)</small>"
        eps = "<br>".join(e(episode_text(x)) for x in it.episodes) or ("-" if it.status != "error" else "")
        note = e(it.error) if it.error else "<br>".join(e(w) for w in it.warnings)
        cls = "err" if it.status == "error" else ("fail" if it.episodes else "")
        dur = "" if it.duration_s is None else f"{it.duration_s / 3600:.2f}"
        rows.append(f"<tr class='{cls}'><td>{link}<br><small>{e(it.log)}</small></td><td>{e(it.vessel or '')}</td>"
                    f"<td>{dur}</td><td>{eps}</td><td>{e(INPUT_TEXT.get(it.status, it.status))}</td>"
                    f"<td><small>{note}</small></td></tr>")
    trouble_html = ("<h2>Thrusters in trouble</h2><table><tr><th>vessel</th><th>thruster</th><th>episodes</th>"
                    "<th>logs</th><th>lowest effectiveness</th></tr>" + "".join(trouble) + "</table>"
                    if trouble else "<h2>Thrusters in trouble</h2><p>None: no log of this batch shows a failure.</p>")
    return ("<!doctype html><html><head><meta charset='utf-8'><title>dpfdi-batch: batch index</title><style>"
            "body{font-family:system-ui,sans-serif;margin:2em auto;max-width:1200px;color:#222}"
            "table{border-collapse:collapse;width:100%}td,th{border:1px solid #ccc;padding:.3em .5em;"
            "vertical-align:top;text-align:left}tr.fail{background:#fff3e0}tr.err{background:#fde8e8}"
            "</style></head><body><h1>Batch index</h1>"
            f"<p>{len(items)} logs: {n_fail} with a thruster failure, {n_err} could not be analysed. "
            f"Started {e(started)}; dpfdi-batch {e(__version__)}; command <code>{e(command)}</code>.</p>"
            + trouble_html + _reserve_html(items) + _health_html(trends or [], out) + "<h2>Logs, worst first</h2>"
            "<table><tr><th>log</th><th>vessel</th><th>duration [h]</th><th>episodes</th><th>input</th>"
            "<th>warnings / error</th></tr>" + "".join(rows) + "</table></body></html>\n")


FLEET_COLUMNS = ("log", "vessel", "start_utc", "duration_h", "input", "verdict", "episodes", "thrusters",
                 "probabilities", "effectiveness", "shorter_alarms", "health", "baseline_health", "reserve_intact_min",
                 "reserve_worst_single_min", "reserve_worst_single_thruster", "warnings", "error", "runtime_s",
                 "tool_version", "skipped")


def fleet_verdict(it: BatchItem) -> str:
    """The fleet table's verdict, a column apart from the input's quality (`input`: ok, degraded, error)."""
    if it.status == "error":
        return "not analysed"
    return "failure found" if it.episodes else "no failure"


def fleet_table(items: list[BatchItem]):
    """One row per log, for polars or a spreadsheet: the input's quality (`input`) and the verdict apart; the
    episodes' thrusters (the group where undecided), the probability of what each names ("bow1 0.91", "bow group
    1.00") and effectiveness, each joined by "; " in episode order; the shorter alarms ("group from-to s");
    each thruster's health over the log ("name effectiveness+-stderr", "; " between thrusters) and each group's
    against the vessel's baseline ("group effectiveness+-stderr", empty where the log was not measured against one);
    the lowest station-keeping reserve over the log, intact and with the worst single failure, and its thruster."""
    import polars as pl

    def joined(values) -> str:
        return "; ".join(values)

    rows = []
    for it in items:
        eps = it.episodes
        intact, worst, who = lowest_reserve(it)
        rows.append({
            "log": it.log, "vessel": it.vessel,
            "start_utc": None if it.start_ns is None else time.strftime("%Y-%m-%dT%H:%M:%SZ",
                                                                         time.gmtime(it.start_ns / 1e9)),
            "duration_h": None if it.duration_s is None else round(it.duration_s / 3600.0, 4),
            "input": it.status, "verdict": fleet_verdict(it), "episodes": len(eps),
            "thrusters": joined(short_culprit(e["thruster"], e["group"]) for e in eps),
            "probabilities": joined(_probability_text(e) for e in eps),
            "effectiveness": joined("" if e.get("effectiveness") is None else f"{e['effectiveness']:.2f}" for e in eps),
            "shorter_alarms": joined(f"{t['group'] or 'undecided'} {t['detected_at_s']:.0f}-{t['ended_at_s']:.0f} s"
                                     for t in it.transients),
            "health": joined(f"{nm} {h['effectiveness']:.2f}+-{h.get('stderr') or 0:.2f}"
                             for nm, h in (it.health or {}).items()),
            "baseline_health": joined(f"{g} {v['effectiveness']:.2f}+-{v.get('stderr') or 0:.2f}"
                                      for g, v in ((it.baseline or {}).get("groups") or {}).items()
                                      if v.get("effectiveness") is not None),
            "reserve_intact_min": intact, "reserve_worst_single_min": worst, "reserve_worst_single_thruster": who,
            "warnings": joined(it.warnings), "error": it.error or "", "runtime_s": round(it.seconds, 3),
            "tool_version": it.tool_version or __version__, "skipped": it.skipped})
    schema = {c: pl.String for c in FLEET_COLUMNS} | {"duration_h": pl.Float64, "episodes": pl.Int64,
                                                        "reserve_intact_min": pl.Float64,
                                                        "reserve_worst_single_min": pl.Float64,
                                                        "runtime_s": pl.Float64, "skipped": pl.Boolean}
    return pl.DataFrame(rows, schema=schema)


def _parquet_bytes(frame) -> bytes:
    import io

    buf = io.BytesIO()
    frame.write_parquet(buf)
    return buf.getvalue()


def update_fleet_health(out: Path, items: list[BatchItem]) -> tuple[list, list[str]]:
    """Add this batch's voyages to each vessel's history `out/fleet/<vessel>/health.parquet` (a voyage analysed
    again replaces its rows), run the trend test on it and draw `health.png` beside it; returns the trends and
    warnings (a history that could not be read is started again from this batch)."""
    import polars as pl

    from ..report.fleet import health_history_figure
    from .health import history_rows, merge_history, trends

    rows: dict[str, list[dict]] = {}
    for it in items:
        if it.baseline and it.summary and it.vessel:
            rows.setdefault(it.vessel, []).extend(
                history_rows(it.vessel, Path(it.log).name, it.start_ns, it.duration_s, it.baseline, it.summary))
    found, warnings = [], []
    for vessel, new in sorted(rows.items()):
        folder = Path(out) / "fleet" / file_name(vessel, "vessel")
        path = folder / "health.parquet"
        old = None
        if path.is_file():
            try:
                old = pl.read_parquet(path)
            except Exception as err:  # polars raises several kinds for a damaged file
                warnings.append(f"{path}: not a readable health history ({type(err).__name__}); started again")
        history = merge_history(old, new)
        tr = trends(history)
        folder.mkdir(parents=True, exist_ok=True)
        write_bytes_atomic(path, _parquet_bytes(history))
        write_bytes_atomic(folder / "health.png", health_history_figure(history, tr, vessel))
        found.extend(tr)
    return found, warnings


def write_index(out: Path, items: list[BatchItem], command: str, started: str) -> tuple[Path, Path]:
    """`batch.json` and `batch.html` in the out folder, the fleet table `fleet.parquet` and `fleet.csv`, and
    each vessel's health history (update_fleet_health), each file written whole or not at all."""
    from .health import DEFAULT_RULE

    table = fleet_table(items)
    write_bytes_atomic(Path(out) / "fleet.parquet", _parquet_bytes(table))
    write_bytes_atomic(Path(out) / "fleet.csv", table.write_csv().encode())
    health, health_warnings = update_fleet_health(out, items)
    doc = {"format": INDEX_FORMAT, "tool_version": __version__, "command": command, "started": started,
           "logs": len(items), "with_failure": sum(1 for it in items if it.episodes),
           "errors": sum(1 for it in items if it.status == "error"),
           "skipped_up_to_date": sum(1 for it in items if it.skipped),
           "health_trend_rule": DEFAULT_RULE.text(), "health_trends": [asdict(t) for t in health],
           "health_warnings": health_warnings, "items": [asdict(it) for it in items]}
    j, h = Path(out) / "batch.json", Path(out) / "batch.html"
    write_bytes_atomic(j, (json.dumps(doc, indent=2) + "\n").encode())
    write_bytes_atomic(h, index_html(items, command, started, health, out).encode())
    return j, h
