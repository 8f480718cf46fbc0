"""Where the package's data files are found (vce_ros.engine.resources), on made-up trees."""
import os

from vce_ros.engine import resources
from vce_ros.engine.definition import DEFAULT_ENGINE, portable_path
from vce_ros.engine.scenario import Scenario


def _tree(root, *dirs):
    for d in dirs:
        (root / d).mkdir(parents=True)
    return root


def test_package_data_beside_the_modules_comes_first(tmp_path):
    site = "venv/lib/python3.11/site-packages"
    _tree(tmp_path, f"{site}/vce_ros/config", "venv/share/vce_ros/config", f"{site}/config")
    assert resources.find_config_dir(str(tmp_path / site / "vce_ros")) == str(
        tmp_path / site / "vce_ros" / "config")


def test_the_share_directory_of_the_same_install_is_next(tmp_path):
    """A colcon install: install/vce_ros/share/vce_ros/config for its lib/.../vce_ros."""
    site = "install/vce_ros/lib/python3.12/site-packages"
    _tree(tmp_path, f"{site}/vce_ros", "install/vce_ros/share/vce_ros/config")
    assert resources.find_config_dir(str(tmp_path / site / "vce_ros")) == str(
        tmp_path / "install/vce_ros/share/vce_ros/config")


def test_the_source_tree_is_the_fallback(tmp_path):
    _tree(tmp_path, "checkout/vce_ros", "checkout/config", "share/vce_ros/config")
    assert resources.find_config_dir(str(tmp_path / "checkout/vce_ros")) == str(
        tmp_path / "checkout/config")


def test_nothing_found_names_the_package_data_place(tmp_path):
    _tree(tmp_path, "lib/python3.11/site-packages/vce_ros")
    modules = tmp_path / "lib/python3.11/site-packages/vce_ros"
    assert resources.find_config_dir(str(modules)) == str(modules / "config")


def test_this_checkout_finds_its_config_and_every_file_in_it():
    assert os.path.isfile(DEFAULT_ENGINE)
    assert DEFAULT_ENGINE.startswith(resources.CONFIG_DIR)
    assert portable_path(DEFAULT_ENGINE) == os.path.join("config", "engine", "vce_generic.yaml")
    assert "e2_fuel_cut" in resources.packaged_scenarios()


def test_a_packaged_scenario_by_name(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    packaged = os.path.join(resources.SCENARIO_DIR, "e2_fuel_cut.yaml")
    assert resources.scenario_file("e2_fuel_cut") == packaged
    assert resources.scenario_file("e2_fuel_cut.yaml") == packaged
    assert Scenario.load("e2_fuel_cut").name == "E2_fuel_cut"
    # a file of that name in the working directory, or a path, is taken as given
    (tmp_path / "e2_fuel_cut.yaml").write_text("name: mine\ncommands: {fuel_flow: [[0, 1]]}\n")
    assert resources.scenario_file("e2_fuel_cut.yaml") == "e2_fuel_cut.yaml"
    assert Scenario.load("e2_fuel_cut.yaml").name == "mine"
    assert resources.scenario_file("sub/e2_fuel_cut") == "sub/e2_fuel_cut"
    assert resources.scenario_file("no_such_scenario") == "no_such_scenario"
