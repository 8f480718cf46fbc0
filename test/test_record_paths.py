"""Output files are written safely, and messages name a file's position, never its content.

An existing file is replaced only with an overwrite option, a symbolic link's target never,
only the file's own folder is created and a study's table stays inside its folder.

The entry points run as real processes (``vce_sim``, ``vce_plant`` over DDS); the files
they write are read back with the independent ``mcap`` reader.
"""
import os
import subprocess
import sys
from pathlib import Path

import pytest
from mcap.reader import make_reader
from ros_helpers import domain, start, wait_exit

from vce_ros.engine.inputs import InputError
from vce_ros.engine.output_files import check_output, open_output, output_dir, output_fd
from vce_ros.runs.runlog import RunLog
from vce_ros.tools.study import Study

ROOT = Path(__file__).resolve().parents[1]
DOMAIN = domain(120)
SECRET = "s3cret-first-line:x:0:0"  # must never appear in a message


def vce_sim(*args, cwd=ROOT):
    """``vce_sim ARGS`` as a process: (exit code, the lines it printed)."""
    out = subprocess.run([sys.executable, "-m", "vce_ros.tools.cli", *map(str, args)],
                         capture_output=True, text=True, timeout=300, cwd=cwd)
    return out.returncode, [x for x in (out.stdout + out.stderr).splitlines() if x.strip()]


def message_count(path):
    """Messages in a run file, read by the mcap library."""
    with open(path, "rb") as fh:
        return sum(1 for _ in make_reader(fh).iter_messages())


# ---- the rule, on its own ----------------------------------------------------------------

def test_existing_file_is_refused_and_kept_unless_overwrite(tmp_path):
    path = tmp_path / "a.csv"
    path.write_text("old")
    with pytest.raises(InputError, match="exists; give --overwrite to replace it"):
        open_output(path, "table")
    assert path.read_text() == "old"
    with open_output(path, "table", overwrite=True) as fh:
        fh.write("new")
    assert path.read_text() == "new"


@pytest.mark.parametrize("overwrite", [False, True])
def test_symlink_is_never_followed(tmp_path, overwrite):
    target = tmp_path / "target.txt"
    target.write_text("precious")
    link = tmp_path / "link.mcap"
    link.symlink_to(target)
    dangling = tmp_path / "dangling.mcap"
    dangling.symlink_to(tmp_path / "nowhere.txt")
    for path in (link, dangling):
        with pytest.raises(InputError, match="is a symbolic link: not followed"):
            output_fd(path, "run file", overwrite)
    assert target.read_text() == "precious"
    assert not (tmp_path / "nowhere.txt").exists()


def test_special_files_are_refused(tmp_path):
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    folder = tmp_path / "folder"
    folder.mkdir()
    for path in (fifo, folder):
        with pytest.raises(InputError, match="is not a regular file"):
            output_fd(path, "run file", overwrite=True)


def test_only_the_files_own_folder_is_created(tmp_path):
    with open_output(tmp_path / "new" / "a.txt", "out") as fh:
        fh.write("x")
    assert (tmp_path / "new" / "a.txt").read_text() == "x"
    with pytest.raises(InputError, match="does not exist .only the output's own folder"):
        check_output(tmp_path / "b" / "c" / "d.txt", "out")
    assert not (tmp_path / "b").exists()


def test_an_output_folder_with_files_needs_overwrite(tmp_path):
    folder = tmp_path / "plots"
    assert output_dir(folder, "--plots") == folder  # new: made
    assert output_dir(folder, "--plots") == folder  # empty: taken
    (folder / "fig.png").write_bytes(b"old")
    with pytest.raises(InputError, match="holds files of an earlier run; give --overwrite"):
        output_dir(folder, "--plots")
    assert output_dir(folder, "--plots", overwrite=True) == folder


def test_old_split_parts_are_refused_before_the_run(tmp_path):
    path = tmp_path / "run.mcap"
    (tmp_path / "run_1.mcap").write_bytes(b"an earlier run's part")
    with pytest.raises(InputError, match="run_1.mcap' of an earlier run exists"):
        RunLog(path, {}, max_bytes=1e6)
    assert not path.exists()
    with RunLog(path, {}, max_bytes=1e6, overwrite=True) as log:
        assert log.path == path
    assert message_count(path) == 0


# ---- vce_sim ------------------------------------------------------------------------------

def test_run_out_refuses_an_existing_file_before_the_run(tmp_path):
    out = tmp_path / "e2.mcap"
    out.write_bytes(b"kept")
    code, lines = vce_sim("run", "e2_fuel_cut", "--solver", "nr", "--out", out)
    assert code == 2 and len(lines) == 1, lines
    assert f"{out.name}' exists" in lines[0] and "--overwrite" in lines[0]
    assert out.read_bytes() == b"kept"
    code, lines = vce_sim("run", "e2_fuel_cut", "--solver", "nr", "--out", out, "--overwrite")
    assert code == 0, lines
    assert message_count(out) > 1000


def test_run_csv_symlink_and_parent_chain_are_refused(tmp_path):
    target = tmp_path / "target.txt"
    target.write_text("precious")
    (tmp_path / "link.csv").symlink_to(target)
    for args, named in (
            (["--csv", tmp_path / "link.csv", "--overwrite"], "symbolic link"),
            (["--out", tmp_path / "a" / "b" / "run.mcap"], "does not exist"),
            (["--csv", tmp_path / "a" / "b" / "run.csv"], "does not exist")):
        code, lines = vce_sim("run", "e2_fuel_cut", "--solver", "nr", *args)
        assert code == 2 and len(lines) == 1 and named in lines[0], lines
    assert target.read_text() == "precious"
    assert not (tmp_path / "a").exists()


def test_recover_and_compare_plots_refuse_existing_outputs(tmp_path):
    out = tmp_path / "r.mcap"
    out.write_bytes(b"kept")
    code, lines = vce_sim("recover", "bags/e2_nr.mcap", out)
    assert code == 2 and "--overwrite" in lines[0] and out.read_bytes() == b"kept", lines
    code, lines = vce_sim("recover", "bags/e2_nr.mcap", out, "--overwrite", "--json")
    assert code == 0 and message_count(out) == message_count(ROOT / "bags/e2_nr.mcap")
    plots = tmp_path / "plots"
    plots.mkdir()
    (plots / "notes.txt").write_text("mine")
    code, lines = vce_sim("compare", "bags/e2_nr.mcap", "bags/e2_nr.mcap", "--plots", plots)
    assert code == 2 and "holds files" in lines[0], lines


@pytest.mark.parametrize("table", ["../outside.csv", "sub/../../outside.csv", "{absolute}"])
def test_a_studys_table_stays_inside_its_folder(tmp_path, table):
    table = table.format(absolute=tmp_path.parent / "x.csv")  # an absolute path, outside
    doc = {"name": "t", "scenario": "e2_fuel_cut", "fixed": {"solver": "nr"}, "table": table}
    with pytest.raises(InputError, match="a path inside the study's folder is required"):
        Study(doc, source=str(tmp_path / "study.yaml"))
    assert Study(dict(doc, table="sub/inside.csv"), str(tmp_path / "s.yaml")).table


# ---- messages name the position, not the content -----------------------------------------

def test_a_file_that_is_not_yaml_is_described_not_quoted(tmp_path):
    secret = tmp_path / "passwd"
    secret.write_text(f"{SECRET}:/root:/bin/bash\ndaemon:x:1:1:daemon\n")
    code, lines = vce_sim("run", secret)
    assert code == 2 and len(lines) == 1, lines
    assert "a text of" in lines[0] and SECRET not in lines[0] and "s3cret" not in lines[0]


def test_a_map_that_is_not_a_map_is_described_not_quoted(tmp_path):
    secret = tmp_path / "fan.map"
    secret.write_text(f"{SECRET}:/root\n")
    from vce_ros.engine.maps.tables import read_map
    with pytest.raises(InputError) as info:
        read_map(secret)
    assert "line 1" in str(info.value) and "s3cret" not in str(info.value)
    secret.write_text("kind compressor\nspeed 0.5 0.6 s3cret\n")
    with pytest.raises(InputError) as info:
        read_map(secret)
    assert "line 2: word 3 is not a number" in str(info.value)
    assert "s3cret" not in str(info.value)


# ---- the live plant ---------------------------------------------------------------------

def plant(tmp_path, name, record, *params):
    """A plant recording to ``record`` for 0.5 s of model time, as fast as it can; exit code."""
    proc = start(tmp_path, name, "vce_plant", DOMAIN,
                 params=[f"record:={record}", "clock:=sim", "real_time_factor:=0.0",
                         "run_duration_s:=0.5", *params])
    code = wait_exit(proc, 240)
    proc.log_file.close()
    return code, proc.log_path.read_text()


def test_plant_refuses_an_existing_record_and_a_symlink(tmp_path):
    record = tmp_path / "run.mcap"
    record.write_bytes(b"an earlier run")
    code, log = plant(tmp_path, "existing", record)
    assert code == 2 and "record_existing:=overwrite" in log and "Traceback" not in log, log
    assert record.read_bytes() == b"an earlier run"
    link = tmp_path / "link.mcap"
    link.symlink_to(record)
    code, log = plant(tmp_path, "link", link, "record_existing:=overwrite")
    assert code == 2 and "symbolic link" in log and "Traceback" not in log, log
    assert record.read_bytes() == b"an earlier run"
    code, log = plant(tmp_path, "overwrite", record, "record_existing:=overwrite")
    assert code == 0, log
    assert message_count(record) > 100
