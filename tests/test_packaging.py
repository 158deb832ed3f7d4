"""The wheel carries schemas/ and pipelines/, and an installed package finds them via importlib.resources."""

import subprocess
import sys
import venv
import zipfile

import pytest

from .conftest import ROOT

CONTRACT_SCHEMAS = {"dpfdi.VesselPose", "dpfdi.VesselVelocity", "dpfdi.ThrusterCommand", "dpfdi.Wind",
                    "dpfdi.SimTruth", "dpfdi.GnssFix", "dpfdi.Heading", "dpfdi.ThrusterSetpoint",
                    "dpfdi.RelativeWind"}


@pytest.fixture(scope="module")
def wheel(tmp_path_factory):
    out = tmp_path_factory.mktemp("dist")
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(out), str(ROOT)], check=True)
    (whl,) = out.glob("dpfdi_batch-*.whl")
    return whl


def test_wheel_contains_schemas_and_pipelines(wheel):
    names = set(zipfile.ZipFile(wheel).namelist())
    assert {f"dpfdi_batch/schemas/{s}.json" for s in CONTRACT_SCHEMAS} <= names
    assert {"dpfdi_batch/pipelines/osc.toml", "dpfdi_batch/pipelines/vessel.toml",
            "dpfdi_batch/pipelines/vessels/osv83.toml"} <= names


def test_installed_wheel_loads_them_through_importlib_resources(wheel, tmp_path):
    env = tmp_path / "venv"
    venv.create(env, with_pip=True)
    py = env / "bin" / "python"
    subprocess.run([str(py), "-m", "pip", "install", "-q", "--no-deps", str(wheel)], check=True)
    code = (
        "import json, importlib.resources as r\n"
        "from dpfdi_batch.resources import data_dir, schema_fields\n"
        "d = data_dir('schemas')\n"
        "assert str(d).startswith(str(r.files('dpfdi_batch'))), d\n"
        "print(sorted(p.name[:-5] for p in d.iterdir()))\n"
        "print(schema_fields('dpfdi.VesselPose'))\n"
        "print((data_dir('pipelines') / 'osc.toml').read_text().count('[pipeline]'))\n"
    )
    out = subprocess.run([str(py), "-c", code], check=True, capture_output=True, text=True, cwd=tmp_path).stdout
    lines = out.splitlines()
    assert CONTRACT_SCHEMAS <= set(eval(lines[0]))
    assert eval(lines[1]) == ("x", "y", "psi")
    assert lines[2] == "1"


def test_both_module_entry_points_run_the_cli():
    """`python -m dpfdi_batch` and `python -m dpfdi_batch.cli` are the same command line as `dpfdi-batch`."""
    for module in ("dpfdi_batch", "dpfdi_batch.cli"):
        done = subprocess.run([sys.executable, "-m", module, "analyze", "--help"], capture_output=True, text=True,
                              check=False)
        assert done.returncode == 0, (module, done.stderr)
        assert "--pipeline" in done.stdout, module


def _imports(folder) -> dict[str, set[str]]:
    """Every module each .py file below `folder` imports (absolute names, relative ones as '.')."""
    import ast

    out = {}
    for path in folder.rglob("*.py"):
        names = set()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                names |= {a.name for a in node.names}
            elif isinstance(node, ast.ImportFrom):
                names.add("." if node.level else node.module or "")
        out[str(path.relative_to(ROOT))] = names
    return out


def test_the_package_never_imports_the_gpl_simulator_and_the_outside_benchmark_takes_nothing_of_the_package():
    """MCSimPython is GPL-3.0: only benchmarks/outside may import it (the tool stays MIT); and the outside simulator
    is independent of the detector: it takes no class of dpfdi_batch."""
    package = _imports(ROOT / "dpfdi_batch")
    assert package and not [p for p, names in package.items() if any(n.startswith("MCSimPython") for n in names)]
    outside = _imports(ROOT / "benchmarks" / "outside")
    assert any(n.startswith("MCSimPython") for names in outside.values() for n in names)
    assert not [p for p, names in outside.items() if any(n.startswith("dpfdi_batch") for n in names)]
