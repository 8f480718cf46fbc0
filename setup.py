"""ament_python package setup of vce_ros (also installable with pip)."""
import glob
import os

from setuptools import find_packages, setup

PACKAGE = "vce_ros"


def config_packages():
    """The config tree as package data: ``vce_ros.config`` (and each subfolder) is ``config/``.

    So that an installed package (pip, a wheel) holds its config, engine, maps, scenarios
    and tuned volumes beside its modules (``vce_ros/engine/resources.py`` finds them).
    """
    folders = sorted({os.path.dirname(p) for p in glob.glob("config/**/*", recursive=True)
                      if os.path.isfile(p)})
    return {PACKAGE + "." + folder.replace(os.sep, "."): folder for folder in folders}


CONFIG_PACKAGES = config_packages()


def data_files():
    """Share files for colcon: package marker, package.xml, launch files, config tree."""
    files = [("share/ament_index/resource_index/packages", ["resource/" + PACKAGE]),
             ("share/" + PACKAGE, ["package.xml"]),
             ("share/" + PACKAGE + "/launch", sorted(glob.glob("launch/*.launch.py")))]
    for folder in sorted({os.path.dirname(p) for p in glob.glob("config/**/*", recursive=True)
                          if os.path.isfile(p)}):
        files.append((os.path.join("share", PACKAGE, folder),
                      [p for p in glob.glob(os.path.join(folder, "*")) if os.path.isfile(p)]))
    return files


setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]) + list(CONFIG_PACKAGES),
    package_dir={PACKAGE + ".config": "config"},
    package_data={name: ["*.yaml", "*.map", "*.json"] for name in CONFIG_PACKAGES},
    data_files=data_files(),
    install_requires=["setuptools", "numpy", "numba", "mcap", "pyyaml"],
    zip_safe=False,
    maintainer="vce_ros developers",
    maintainer_email="dev@vce-ros.invalid",
    description="Variable cycle engine plant for ROS 2 (improved volumetric dynamics, NR)",
    license="Apache-2.0",
    tests_require=["pytest"],
    entry_points={"console_scripts": [
        "vce_sim = vce_ros.tools.cli:console",
        "vce_plant = vce_ros.nodes.entry:plant",
        "vce_plant_managed = vce_ros.nodes.entry:plant_managed",
        "vce_live_view = vce_ros.nodes.entry:live_view",
        "vce_scenario = vce_ros.nodes.entry:scenario",
        "vce_replay = vce_ros.nodes.entry:replay",
        "vce_speed_controller = vce_ros.nodes.entry:speed_controller",
    ]},
)
