"""Hostile logs (tests/hostile.py) get a clear error or a degraded result that names the problem: never an
internal error, never a raw control byte on the terminal, never a partial output, the input never changed."""

import hashlib
import json
import subprocess
import sys

import pytest
from typer.testing import CliRunner

from dpfdi_batch.cli import app
from dpfdi_batch.report.contract import summary_problems

from .conftest import make_log
from .hostile import CORPUS, Hostile

MEMORY_LIMIT_MB = 1000


@pytest.fixture(scope="module")
def base(tmp_path_factory):
    return make_log(tmp_path_factory.mktemp("base") / "base.mcap", scenario={"duration_s": 900.0, "seed": 12},
                    failures=[])


@pytest.mark.parametrize("case", CORPUS, ids=lambda c: c.name)
def test_a_hostile_log_is_answered_clearly(case: Hostile, base, tmp_path):
    log = tmp_path / f"{case.name}.mcap"
    case.build(base, log)
    sha = hashlib.sha256(log.read_bytes()).hexdigest()
    out = tmp_path / "out"
    result = CliRunner().invoke(app, ["analyze", str(log), "--out", str(out), "--no-report", "--no-mcap"])
    text = result.output
    assert result.exit_code in case.exit_codes, text
    assert "internal error" not in text and "Traceback" not in text
    assert not any(ch in text for ch in "\x1b\x07\r"), repr(text)
    assert hashlib.sha256(log.read_bytes()).hexdigest() == sha  # input untouched
    assert not list(out.glob("*.part")) and not list(out.glob(".*tmp*"))
    summary_path = out / f"{case.name}.summary.json"
    if result.exit_code == 2:
        assert case.told in text and log.name in text
        assert not summary_path.exists()
    else:
        doc = json.loads(summary_path.read_text())
        assert summary_problems(doc) == []
        if case.unread:  # not decoded at all: the voyage's own topics are all the analysis reads
            assert not any(case.unread in w for w in doc["warnings"]), doc["warnings"]
            assert doc["input_sha256"] == sha
        else:
            assert doc["status"] == "degraded"
            assert any(case.told in w for w in doc["warnings"]), doc["warnings"]


def test_a_decompression_bomb_stays_within_memory(base, tmp_path):
    log = tmp_path / "bomb.mcap"
    next(c for c in CORPUS if c.name == "bomb").build(base, log)
    code = ("import resource, sys\n"
            "from dpfdi_batch.runner import analyze_file\n"
            f"analyze_file({str(log)!r}, {str(tmp_path / 'out')!r}, report=False, annotated=False)\n"
            "print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss // 1024)\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert int(done.stdout.split()[-1]) < MEMORY_LIMIT_MB


@pytest.mark.parametrize("case", [c for c in CORPUS if 2 not in c.exit_codes], ids=lambda c: c.name)
def test_a_hostile_log_gets_every_output_whole_within_memory(case: Hostile, base, tmp_path):
    """With the report and the annotated copy too (the copy is re-packed from what is readable): every output
    listed is there and opens, the HTML holds no raw control character, the annotated MCAP's index matches its
    data, and the process stays under MEMORY_LIMIT_MB."""
    from mcap.reader import make_reader

    log = tmp_path / f"{case.name}.mcap"
    case.build(base, log)
    out = tmp_path / "out"
    code = ("import resource, sys\n"
            "from dpfdi_batch.runner import analyze_file\n"
            f"analyze_file({str(log)!r}, {str(out)!r})\n"
            "print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss // 1024)\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    assert int(done.stdout.split()[-1]) < MEMORY_LIMIT_MB
    doc = json.loads((out / f"{case.name}.summary.json").read_text())
    assert summary_problems(doc) == [] and doc["status"] == "degraded"
    assert sorted(p.name for p in out.iterdir()) == sorted([*doc["outputs"], f"{case.name}.summary.json"])
    page = (out / f"{case.name}.report.html").read_text()
    assert not any(ch in page for ch in "\x1b\x07\u202e")
    annotated = out / f"{case.name}.annotated.mcap"
    if annotated.name in doc["outputs"]:
        with open(annotated, "rb") as fh:
            reader = make_reader(fh, validate_crcs=True)
            stats = reader.get_summary().statistics
            assert stats.message_count == sum(1 for _ in reader.iter_messages())
