"""fluidplan from a built wheel, installed in a fresh virtual environment and run outside
the checkout: the CLI works, the API ships py.typed, and the commands whose data lives in
the checkout say so instead of writing into site-packages.

Slow (a wheel build and a venv, ~30-60 s), so ``-m slow`` only.  The build needs
setuptools >= 77 in pip's isolated build environment (from the package index or pip's
cache); the installed package takes its dependencies from this interpreter's environment.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
import sysconfig
import venv
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

pytestmark = pytest.mark.slow


def _run(args, cwd, **kw):
    return subprocess.run([str(a) for a in args], cwd=cwd, capture_output=True, text=True,
                          timeout=600, **kw)


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("wheel")
    build = _run([sys.executable, "-m", "pip", "wheel", ROOT, "--no-deps", "-q", "-w",
                  tmp / "dist"], cwd=tmp)
    assert build.returncode == 0, build.stderr
    (wheel,) = (tmp / "dist").glob("fluidplan-*.whl")
    env_dir = tmp / "venv"
    venv.EnvBuilder(with_pip=True).create(env_dir)
    py = env_dir / "bin" / "python"
    site = Path(_run([py, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                     cwd=tmp).stdout.strip())
    # numpy, scipy, ... from this environment (a path entry: its own .pth files, among
    # them an editable fluidplan, are not read, and the wheel's copy comes first)
    (site / "deps.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    inst = _run([py, "-m", "pip", "install", "--no-deps", "-q", wheel], cwd=tmp)
    assert inst.returncode == 0, inst.stderr
    work = tmp / "work"
    work.mkdir()
    return py, env_dir / "bin" / "fluidplan", site, work


def _files(folder: Path) -> set[Path]:
    return {p for p in folder.rglob("*") if "__pycache__" not in p.parts}


def test_the_installed_package_is_the_wheel_and_typed(installed):
    py, _, site, work = installed
    got = _run([py, "-c", "import fluidplan, fluidplan.api; print(fluidplan.__file__); "
                "print(fluidplan.Robot, fluidplan.Shape)"], cwd=work)
    assert got.returncode == 0, got.stderr
    assert got.stdout.splitlines()[0] == str(site / "fluidplan" / "__init__.py")
    assert (site / "fluidplan" / "py.typed").is_file()
    assert list(site.glob("fluidplan-*.dist-info/licenses/LICENSE"))


def test_the_cli_runs_a_bundled_scenario(installed):
    _, exe, _, work = installed
    assert _run([exe, "--help"], cwd=work).returncode == 0
    shutil.copytree(ROOT / "configs", work / "configs", dirs_exist_ok=True)
    shutil.copytree(ROOT / "maps", work / "maps", dirs_exist_ok=True)
    r = _run([exe, "run", "configs/demo.yaml", "-o", "out", "-q"], cwd=work)
    assert r.returncode == 0, r.stderr
    assert {p.name for p in (work / "out").iterdir()} >= {"paths.csv", "summary.csv",
                                                          "potential.npz"}
    # the ROS scenario in a batch of a spawned process pool (its workers import the wheel's
    # fluidplan), then an animation and an SVG of it
    r = _run([exe, "batch", "configs/ros.yaml", "configs/demo.yaml", "-o", "b", "--jobs", "2",
              "-q"], cwd=work)
    assert r.returncode == 0, r.stderr
    doc = json.loads((work / "b" / "batch.json").read_text())
    assert [e["exit_code"] for e in doc["scenarios"]] == [0, 0]
    for fmt in ("gif", "svg"):
        r = _run([exe, "render", "b/ros/potential.npz", "--paths", "b/ros/paths.csv", "-s",
                  "configs/ros.yaml", "-o", f"ros.{fmt}", "-q"], cwd=work)
        assert r.returncode == 0 and (work / f"ros.{fmt}").stat().st_size > 1000, r.stderr


def test_checkout_data_is_asked_for_not_written_into_site_packages(installed):
    py, exe, site, work = installed
    before = _files(site / "fluidplan")
    r = _run([exe, "bench", "quality", "--quick"], cwd=work)
    assert r.returncode == 2
    assert "source checkout" in r.stderr and "--scen FILE.scen" in r.stderr
    assert "Traceback" not in r.stderr
    # the figures are a documentation program of the checkout, not a module of the wheel
    fig = _run([py, "-m", "fluidplan.figures"], cwd=work)
    assert fig.returncode != 0 and "No module named fluidplan.figures" in fig.stderr
    out = work / "figures"
    built = _run([py, ROOT / "docs" / "figures" / "build.py", out], cwd=work)
    assert built.returncode == 0, built.stderr
    assert (out / "fig01_flow.png").is_file() and (out / "index.md").is_file()
    assert _files(site / "fluidplan") == before
