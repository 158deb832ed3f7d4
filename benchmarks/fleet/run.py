"""Fleet throughput: a batch of logs with 1 and 2 worker processes, the same on a Dask LocalCluster, and the
skip path of a second run (every log up to date).

    python -m benchmarks.fleet.run --logs 20
    python -m benchmarks.fleet.run --logs 4 --source benchmarks/data/speed/voyage_24h.mcap \
        --results benchmarks/results/fleet-night.json          # full-length nights: a day of log each

Each configuration runs `--repeat` times in interleaved rounds and the fastest is kept (all are in the results):
this machine's speed drifts by tens of percent between minutes. `dask_running2` is the batch sent to a scheduler
and two workers started beforehand with Dask's own commands (as a fleet's cluster is), so it leaves out the
cluster's start and stop that `--scheduler local` pays. The logs are the sample logs (or the `--source` files)
copied round-robin to `--logs` files (samples: 45 to 50 min of log each); each run is the `dpfdi-batch batch`
command in a fresh process, summaries only (`--no-report`), into its own output folder. Results:
benchmarks/results/fleet.json.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import shutil
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def _batch(logs: Path, out: Path, *extra: str) -> float:
    t0 = time.perf_counter()
    run = subprocess.run([sys.executable, "-m", "dpfdi_batch", "batch", str(logs), "--out", str(out), "--no-report",
                          *extra], capture_output=True, text=True)
    if run.returncode not in (0, 1):
        raise SystemExit(f"batch failed ({run.returncode}): {run.stderr[-2000:]}")
    return time.perf_counter() - t0


WORKER_CONFIG = "distributed:\n  nanny:\n    pre-spawn-environ:\n      MALLOC_TRIM_THRESHOLD_: null\n"


@contextlib.contextmanager
def _running_cluster(workers: int):
    """`dask scheduler` and `dask worker` started with Dask's own commands on loopback, up before it yields."""
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        port = sock.getsockname()[1]
    address = f"tcp://127.0.0.1:{port}"
    config = tempfile.TemporaryDirectory(prefix="dask-config-")  # the worker configuration the README gives
    (Path(config.name) / "dpfdi.yaml").write_text(WORKER_CONFIG)
    procs = [subprocess.Popen(["dask", "scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    try:
        env = {**os.environ, "DASK_CONFIG": config.name}
        procs.append(subprocess.Popen(["dask", "worker", address, "--nworkers", str(workers), "--nthreads", "1",
                                       "--no-dashboard"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                      env=env))
        from dask.distributed import Client

        with Client(address, timeout="60s") as client:
            client.wait_for_workers(workers, timeout=120)
        yield address
    finally:
        for p in reversed(procs):
            p.terminate()
            p.wait(timeout=30)
        config.cleanup()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--logs", type=int, default=20)
    ap.add_argument("--results", type=Path, default=ROOT / "benchmarks" / "results" / "fleet.json")
    ap.add_argument("--repeat", type=int, default=2, help="interleaved rounds; the fastest run of each is kept")
    ap.add_argument("--source", type=Path, nargs="+", help="logs to copy round-robin instead of the sample logs "
                                                          "(benchmarks/speed/run.py makes 1 h to 48 h ones)")
    args = ap.parse_args(argv)
    samples = sorted(args.source) if args.source else sorted((ROOT / "sample_logs").glob("*.mcap"))
    with tempfile.TemporaryDirectory() as tmp:
        logs = Path(tmp) / "logs"
        logs.mkdir()
        for i in range(args.logs):
            shutil.copy(samples[i % len(samples)], logs / f"{i:03d}-{samples[i % len(samples)].name}")
        from dpfdi_batch.logio import read_log

        hours = sum((lambda r: (r.end_ns - r.start_ns) / 3.6e12)(read_log(p)) for p in logs.glob("*.mcap"))
        row = {"logs": args.logs, "log_hours": hours, "date": time.strftime("%Y-%m-%d"),
               "command": "python -m benchmarks.fleet.run " + " ".join(argv if argv is not None else sys.argv[1:])}
        runs = {name: [] for name in ("jobs1", "jobs2", "dask_local2", "dask_running2")}
        for k in range(args.repeat):  # interleaved rounds, the fastest of each kept: the host's load drifts
            for name, extra in (("jobs1", ["--jobs", "1"]), ("jobs2", ["--jobs", "2"]),
                                ("dask_local2", ["--jobs", "2", "--scheduler", "local"])):
                runs[name].append(_batch(logs, Path(tmp) / f"{name}-{k}", *extra))
                print(f"{name}: {runs[name][-1]:.1f} s", flush=True)
            with _running_cluster(2) as address:  # a scheduler and workers up before the batch, as on a fleet
                runs["dask_running2"].append(_batch(logs, Path(tmp) / f"dask_running2-{k}", "--scheduler", address))
                print(f"dask_running2: {runs['dask_running2'][-1]:.1f} s", flush=True)
        for name, times in runs.items():
            row[f"{name}_s"] = min(times)
            row[f"{name}_all_s"] = [round(t, 2) for t in times]
        row["rerun_skip_s"] = _batch(logs, Path(tmp) / "jobs2-0", "--jobs", "2")
        print(f"rerun (all up to date): {row['rerun_skip_s']:.1f} s", flush=True)
    row["hours_per_minute"] = {k[:-2]: hours / (row[k] / 60.0)
                               for k in ("jobs1_s", "jobs2_s", "dask_local2_s", "dask_running2_s")}
    row["speedup_2_workers"] = row["jobs1_s"] / row["jobs2_s"]
    row["dask_overhead"] = row["dask_local2_s"] / row["jobs2_s"] - 1.0
    row["dask_running_overhead"] = row["dask_running2_s"] / row["jobs2_s"] - 1.0
    print(json.dumps(row, indent=1))
    args.results.write_text(json.dumps(row, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
