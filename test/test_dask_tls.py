"""A study on a local Dask cluster over TLS: certificates by option, the same table as locally.

The certificates (a CA, the cluster's, the client's, and a client of another CA) are made
with the ``openssl`` command in a temporary folder; the cluster runs in this process
(``LocalCluster``, one thread worker: CPU-light), ``vce_sim batch`` in its own process.
"""
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

distributed = pytest.importorskip("distributed")
if shutil.which("openssl") is None:  # pragma: no cover - every CI image has it
    pytest.skip("the openssl command makes the test certificates", allow_module_level=True)

ROOT = Path(__file__).resolve().parents[1]
STUDY = """name: tls_study
scenario: e2_fuel_cut
fixed: {solver: nr}
grid: {ambient.altitude_m: [0.0, 2000.0]}
"""


def openssl(*args, cwd):
    subprocess.run(["openssl", *args], cwd=cwd, check=True, capture_output=True, timeout=60)


def certificate(folder, name, ca):
    """``name``.pem and ``name``.key, signed by the CA ``ca`` (its .pem and .key)."""
    openssl("req", "-new", "-newkey", "rsa:2048", "-nodes", "-keyout", f"{name}.key",
            "-out", f"{name}.csr", "-subj", f"/CN={name}", cwd=folder)
    (folder / f"{name}.ext").write_text("subjectAltName=IP:127.0.0.1,DNS:localhost\n")
    openssl("x509", "-req", "-in", f"{name}.csr", "-CA", f"{ca}.pem", "-CAkey", f"{ca}.key",
            "-CAcreateserial", "-out", f"{name}.pem", "-days", "2",
            "-extfile", f"{name}.ext", cwd=folder)


def authority(folder, name):
    """A self-signed CA ``name``.pem / ``name``.key."""
    openssl("req", "-x509", "-newkey", "rsa:2048", "-nodes", "-keyout", f"{name}.key",
            "-out", f"{name}.pem", "-days", "2", "-subj", f"/CN={name}", cwd=folder)


@pytest.fixture(scope="module")
def certs(tmp_path_factory):
    folder = tmp_path_factory.mktemp("certs")
    authority(folder, "ca")
    authority(folder, "other_ca")
    for name in ("cluster", "client"):
        certificate(folder, name, "ca")
    certificate(folder, "stranger", "other_ca")
    return folder


@pytest.fixture(scope="module")
def tls_cluster(certs):
    sec = distributed.Security(
        tls_ca_file=str(certs / "ca.pem"), require_encryption=True,
        tls_scheduler_cert=str(certs / "cluster.pem"),
        tls_scheduler_key=str(certs / "cluster.key"),
        tls_worker_cert=str(certs / "cluster.pem"), tls_worker_key=str(certs / "cluster.key"),
        tls_client_cert=str(certs / "client.pem"), tls_client_key=str(certs / "client.key"))
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                                  protocol="tls://", host="127.0.0.1", security=sec,
                                  dashboard_address=None) as cluster:
        yield cluster.scheduler_address


def batch(tmp_path, out, *args):
    """``vce_sim batch`` of the small study: (exit code, printed lines)."""
    study = tmp_path / "study.yaml"
    study.write_text(STUDY)
    proc = subprocess.run([sys.executable, "-m", "vce_ros.tools.cli", "batch", str(study),
                           "--out", str(out), *map(str, args)], capture_output=True,
                          text=True, timeout=600, cwd=ROOT)
    return proc.returncode, [x for x in (proc.stdout + proc.stderr).splitlines() if x.strip()]


def test_a_study_on_a_tls_cluster_gives_the_local_table(tmp_path, certs, tls_cluster):
    assert tls_cluster.startswith("tls://")
    code, lines = batch(tmp_path, tmp_path / "tls.csv", "--scheduler", tls_cluster,
                        "--tls-ca-file", certs / "ca.pem", "--tls-cert", certs / "client.pem",
                        "--tls-key", certs / "client.key")
    assert code == 0, lines
    code, lines = batch(tmp_path, tmp_path / "local.csv", "--workers", "1")
    assert code == 0, lines
    table = (tmp_path / "tls.csv").read_text()
    assert table == (tmp_path / "local.csv").read_text()
    assert len(table.splitlines()) == 3  # the header and two cases


def test_a_client_of_another_ca_is_refused(tmp_path, certs, tls_cluster):
    code, lines = batch(tmp_path, tmp_path / "x.csv", "--scheduler", tls_cluster,
                        "--tls-ca-file", certs / "other_ca.pem",
                        "--tls-cert", certs / "stranger.pem",
                        "--tls-key", certs / "stranger.key")
    assert code == 2 and len(lines) == 1 and "cannot be reached" in lines[0], lines
    assert not (tmp_path / "x.csv").exists() or len(
        (tmp_path / "x.csv").read_text().splitlines()) <= 1


@pytest.mark.parametrize("args, named", [
    (["--scheduler", "tcp://127.0.0.1:1", "--tls-ca-file", "{ca}", "--tls-cert", "{cert}"],
     "a tls://HOST:PORT address is required"),
    (["--scheduler", "tls://127.0.0.1:1", "--tls-ca-file", "{ca}"], "TLS needs --tls-cert"),
    (["--scheduler", "tls://127.0.0.1:1", "--tls-ca-file", "{missing}", "--tls-cert", "{cert}"],
     "cannot be read")])
def test_bad_tls_options_exit_2(tmp_path, certs, args, named):
    files = {"ca": certs / "ca.pem", "cert": certs / "client.pem",
             "missing": certs / "missing.pem"}
    code, lines = batch(tmp_path, tmp_path / "x.csv", *(a.format(**files) for a in args))
    assert code == 2 and len(lines) == 1 and named in lines[0], lines
