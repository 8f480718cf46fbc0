"""A non-editable install works outside the source tree (``pip install .`` and a wheel).

One fresh venv in a tmp dir gets vce_ros from a wheel built out of a copy of the source
tree, which is what ``pip install .`` does (build a wheel, install it). Its other packages
are the suite's own: a path file (``.pth``) puts the suite's site-packages after the venv's,
with the start-up hooks of the ROS wheels, but not the suite's editable vce_ros. (Installing
requirements.txt from the package index again took some 80 s of CPU and three minutes;
that the run requirements alone provide every import of vce_ros is
``test_packaging.test_the_run_requirements_provide_every_import_of_the_package``, and
``scripts/setup.sh`` installs them from the index on every fresh clone.) From a directory
that is not the source tree it then runs ``vce_sim steady``, ``vce_sim run`` of a packaged
scenario (by name) and ``vce_plant`` over DDS with the packaged tuned volumes table, each
from the installed package (checked by its path). A second test installs the same copy with
``pip install DIR`` over it.

The venv's numba cache is seeded with the source tree's (numba keys a cache on the
source's sha256, so an entry of other code is not used), which spares a minute of
compiling when the suite has compiled the kernels already.

The last test makes the installed package folder read-only (``chattr +i``) and checks that
a kernel is then compiled into the per-user numba cache (``~/.cache/numba``).

Marked ``install`` (runs in the normal suite; ``-m "not install"`` leaves it out).
"""
import json
import os
import pathlib
import shutil
import subprocess
import sys
import sysconfig
import zipfile

import pytest
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64

from ros_helpers import Listener, child_env, domain

ROOT = pathlib.Path(__file__).resolve().parents[1]
DOMAIN_ID = domain(20)
SOURCES = ("setup.py", "setup.cfg", "package.xml", "README.md", "resource", "config", "launch",
           "vce_ros")
NUMBA_CACHE = ("*.nbi", "*.nbc")
pytestmark = [pytest.mark.install, pytest.mark.timeout(900)]


def _run(cmd, cwd, timeout=600, env=None):
    """Run a command; its stdout (AssertionError with its output unless exit code 0)."""
    proc = subprocess.run([str(c) for c in cmd], cwd=cwd, capture_output=True, text=True,
                          timeout=timeout, env=env)
    assert proc.returncode == 0, (f"{' '.join(map(str, cmd))} -> {proc.returncode}\n"
                                  f"{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}")
    return proc.stdout


def _copy_sources(dest):
    """The files a build reads, copied (no caches, no egg-info, no venv)."""
    junk = shutil.ignore_patterns("__pycache__", "*.egg-info", *NUMBA_CACHE)
    for name in SOURCES:
        src = ROOT / name
        if src.is_dir():
            shutil.copytree(src, dest / name, ignore=junk)
        else:
            shutil.copy2(src, dest / name)


def _seed_numba_cache(site):
    """Copy the source tree's numba cache files beside the installed modules."""
    for pattern in NUMBA_CACHE:
        for f in (ROOT / "vce_ros").rglob(pattern):
            target = site / f.relative_to(ROOT)
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(f, target)


def _add_suite_packages(site):
    """A path file in ``site``: the suite's site-packages, after the venv's own, with its hooks.

    The hooks are the import lines of the suite's path files (the ROS wheels' library
    set-up), but for those of an editable vce_ros, whose finder would import the source tree.
    """
    suite = pathlib.Path(sysconfig.get_path("purelib"))
    lines = [str(suite)]
    for pth in sorted(suite.glob("*.pth")):
        if "vce_ros" not in pth.name:
            lines += [line for line in pth.read_text().splitlines()
                      if line.startswith("import ") and "vce_ros" not in line]
    (site / "_vce_test_suite_packages.pth").write_text("\n".join(lines) + "\n")


@pytest.fixture(scope="module")
def venv(tmp_path_factory):
    """(python, bin dir, source copy, wheel, elsewhere dir) of a venv with vce_ros installed."""
    base = tmp_path_factory.mktemp("install")
    src, wheels, elsewhere = base / "src", base / "wheels", base / "elsewhere"
    for d in (src, wheels, elsewhere):
        d.mkdir()
    _copy_sources(src)
    _run([sys.executable, "-m", "venv", base / "venv"], base)
    bindir = base / "venv" / "bin"
    python = bindir / "python"
    site = pathlib.Path(_run([python, "-c", "import sysconfig; print(sysconfig.get_path("
                                            "'purelib'))"], base).strip())
    _add_suite_packages(site)
    _run([python, "-m", "pip", "wheel", "-q", "--no-deps", "-w", wheels, src], base)
    wheel = next(wheels.glob("vce_ros-*.whl"))
    _run([python, "-m", "pip", "install", "-q", "--no-deps", wheel], base)
    _seed_numba_cache(site)
    return python, bindir, src, wheel, elsewhere


def test_wheel_holds_every_config_file(venv):
    """Each file of config/ is package data in the wheel (and in the colcon share tree)."""
    wheel = venv[3]
    names = set(zipfile.ZipFile(wheel).namelist())
    config = sorted(p.relative_to(ROOT).as_posix() for p in (ROOT / "config").rglob("*")
                    if p.is_file())
    assert config
    missing = [c for c in config if f"vce_ros/{c}" not in names]
    assert not missing, f"not in the wheel as package data: {missing}"
    share = [c for c in config if f"vce_ros-0.1.0.data/data/share/vce_ros/{c}" not in names]
    assert not share, f"not in the wheel's share/vce_ros: {share}"


def test_installed_package_runs_outside_the_source_tree(venv):
    """vce_sim steady, vce_sim run of a packaged scenario, vce_plant: all from site-packages."""
    python, bindir, src, _, elsewhere = venv
    where = _run([python, "-c", "import vce_ros.engine.resources as r, vce_ros; "
                  "print(r.CONFIG_DIR); print(vce_ros.__file__)"], elsewhere).split()
    assert "site-packages" in where[0] and where[0].endswith(os.path.join("vce_ros", "config"))
    assert not where[1].startswith(str(ROOT)) and not where[1].startswith(str(src))
    assert where[1].startswith(str(bindir.parent))  # the venv's own, not the suite's
    steady = json.loads(_run([bindir / "vce_sim", "steady", "--fuel-flow", "1.2", "--json"],
                             elsewhere))
    assert steady["converged"] is True and 1000.0 < steady["nl_rpm"] < 20000.0
    run = json.loads(_run([bindir / "vce_sim", "run", "e2_fuel_cut", "--json"], elsewhere))
    assert run["ok"] is True and run["scenario"] == "E2_fuel_cut" and run["steps"] > 1000
    _plant_works(bindir / "vce_plant", elsewhere)


def _plant_works(exe, cwd):
    """The installed plant starts on its packaged engine and tuned table and follows fuel."""
    ns = "/vce"
    log = open(cwd / "plant.log", "w")
    proc = subprocess.Popen([str(exe), "--ros-args", "-p", "clock:=sim",
                             "-p", "real_time_factor:=4.0", "-p", "volumes_mode:=adaptive",
                             "-p", "step:=0.005"], cwd=cwd, stdout=log,
                            stderr=subprocess.STDOUT, env=child_env(DOMAIN_ID))
    proc.name, proc.log_path = "vce_plant", cwd / "plant.log"
    lis = Listener(DOMAIN_ID, {"/clock": Clock, f"{ns}/rotor/low_speed": JointState},
                   publish={f"{ns}/cmd/fuel_flow": Float64}, name="install_probe")
    try:
        lis.spin_until(lambda: lis.clock_s() > 0.5, 240, "the installed plant's /clock",
                       (proc,))
        speed = f"{ns}/rotor/low_speed"
        lis.spin_until(lambda: speed in lis.last, 30, "rotor/low_speed", (proc,))
        start = lis.last[speed].velocity[0]
        lis.pubs[f"{ns}/cmd/fuel_flow"].publish(Float64(data=0.8))
        lis.spin_until(lambda: lis.last[speed].velocity[0] < 0.97 * start, 60,
                       "nL to fall after a fuel cut", (proc,))
    finally:
        lis.close()
        if proc.poll() is None:
            proc.send_signal(2)
            proc.wait(timeout=30)
        log.close()
    assert proc.returncode == 0, proc.log_path.read_text()[-3000:]


def test_pip_install_of_the_source_directory(venv):
    """``pip install DIR`` (not editable) over the wheel: the route of ``pip install .``."""
    python, bindir, src, _, elsewhere = venv
    _run([python, "-m", "pip", "install", "-q", "--no-deps", "--force-reinstall", "."], src)
    site = pathlib.Path(_run([python, "-c", "import sysconfig; print(sysconfig.get_path("
                                            "'purelib'))"], elsewhere).strip())
    _seed_numba_cache(site)
    assert (site / "vce_ros" / "config" / "volumes_tuned.yaml").is_file()
    steady = json.loads(_run([bindir / "vce_sim", "steady", "--fuel-flow", "1.2", "--json"],
                             elsewhere))
    assert steady["converged"] is True


def _chattr(flag, root):
    """``chattr FLAG`` on every folder under ``root`` (immutable: not even root writes there)."""
    folders = [str(p) for p in [root, *root.rglob("*")] if p.is_dir()]
    return subprocess.run(["chattr", flag, *folders], capture_output=True).returncode == 0


def test_a_read_only_install_caches_its_kernels_per_user(venv, tmp_path):
    """With the package folder read-only, a kernel is compiled into ~/.cache/numba.

    The kernel is the first every command runs (``flight_condition``'s free-stream state):
    before the call its cache is cold, after it warm, read from the per-user folder, and
    nothing is written beside the installed modules. Where numba puts a kernel's cache is
    the same for every kernel (its locator, chosen when the kernel is made), so one that
    compiles in a second stands for all of them; a whole command in a writable install is
    ``test_installed_package_runs_outside_the_source_tree``.
    """
    python, _, _, _, elsewhere = venv
    package = pathlib.Path(_run([python, "-c", "import vce_ros, os; print(os.path.dirname("
                                 "vce_ros.__file__))"], elsewhere).strip())
    for pattern in NUMBA_CACHE:  # no seeded cache beside the modules: a cold install
        for f in package.rglob(pattern):
            f.unlink()
    home = tmp_path / "home"
    home.mkdir()
    env = {k: v for k, v in os.environ.items() if k not in ("NUMBA_CACHE_DIR", "XDG_CACHE_HOME")}
    env["HOME"] = str(home)
    if shutil.which("chattr") is None or not _chattr("+i", package):
        _chattr("-i", package)
        pytest.skip("no chattr +i here (a file system without immutable folders)")
    cached = [python, "-c", "from vce_ros.engine.kernel_cache import is_cached; "
              "from vce_ros.engine.thermo import atmosphere; "
              "print(is_cached(atmosphere.free_stream_total))"]
    compute = [python, "-c", "import json; from vce_ros.engine.thermo.atmosphere import "
               "flight_condition; print(json.dumps(flight_condition(11000.0, 0.9)))"]
    try:
        before = _run(cached, elsewhere, env=env).strip()
        p0, t0, pt0, tt0, v0 = json.loads(_run(compute, elsewhere, env=env))
        after = _run(cached, elsewhere, env=env).strip()
    finally:
        assert _chattr("-i", package)
    assert (before, after) == ("False", "True")
    assert p0 == pytest.approx(22632.0, rel=1e-3) and t0 == pytest.approx(216.65, rel=1e-4)
    assert tt0 > t0 and pt0 > p0 and v0 == pytest.approx(0.9 * (1.4 * 287.05 * t0) ** 0.5,
                                                           rel=2e-3)
    assert list((home / ".cache" / "numba").rglob("atmosphere.free_stream_total-*.nbi"))
    assert not [f for pattern in NUMBA_CACHE for f in package.rglob(pattern)]
