"""The package is right by construction: a colcon-style install, the ament
marker, console scripts in lib/cmsoccer answering --help, and config files
whose values equal each node's built-in defaults."""
from __future__ import annotations

import ast
import importlib
import os
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]


def setup_nodes() -> dict:
    tree = ast.parse((ROOT / "setup.py").read_text())
    for node in tree.body:
        if isinstance(node, ast.Assign) and getattr(node.targets[0], "id", "") == "NODES":
            return ast.literal_eval(node.value)
    raise AssertionError("setup.py has no NODES table")


@pytest.fixture(scope="module")
def colcon_install(tmp_path_factory):
    """Install as colcon's ament_python build does, into a fresh prefix."""
    prefix = tmp_path_factory.mktemp("install")
    build = tmp_path_factory.mktemp("build")
    subprocess.run([sys.executable, "setup.py", "-q", "build", "--build-base", str(build / "b"),
                    "egg_info", "--egg-base", str(build),
                    "install", "--prefix", str(prefix), "--single-version-externally-managed",
                    "--record", str(build / "record.txt")],
                   cwd=ROOT, check=True, capture_output=True)
    return prefix


def test_marker_package_xml_and_config_land_in_share(colcon_install):
    share = colcon_install / "share"
    assert (share / "ament_index/resource_index/packages/cmsoccer").is_file()
    assert (share / "cmsoccer/package.xml").is_file()
    for cfg in (ROOT / "config").glob("*.yaml"):
        assert (share / "cmsoccer/config" / cfg.name).is_file()


@pytest.mark.parametrize("node", sorted(setup_nodes()))
def test_every_node_is_a_script_in_lib_cmsoccer_that_answers_help(colcon_install, node):
    script = colcon_install / "lib/cmsoccer" / node
    assert script.is_file() and os.access(script, os.X_OK)
    site = next(colcon_install.glob("lib/python3*/site-packages"))
    env = dict(os.environ, PYTHONPATH=f"{site}{os.pathsep}{os.environ.get('PYTHONPATH', '')}")
    out = subprocess.run([sys.executable, str(script), "--help"], env=env, cwd="/",
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert f"usage: {node}" in out.stdout
    assert "parameters" in out.stdout


def test_package_xml_is_format_3_ament_python_and_declares_imports():
    root = ET.parse(ROOT / "package.xml").getroot()
    assert root.get("format") == "3"
    assert root.findtext("name") == "cmsoccer"
    assert root.find("export/build_type").text == "ament_python"
    deps = {e.text for e in root.findall("exec_depend")}
    for needed in ("rclpy", "std_msgs", "geometry_msgs", "sensor_msgs", "nav_msgs", "diagnostic_msgs",
                   "rosgraph_msgs", "builtin_interfaces", "python3-numpy", "python3-yaml"):
        assert needed in deps


def test_setup_cfg_puts_scripts_where_ros2_run_looks():
    text = (ROOT / "setup.cfg").read_text()
    assert "script_dir=$base/lib/cmsoccer" in text
    assert "install_scripts=$base/lib/cmsoccer" in text


@pytest.mark.parametrize("node", sorted(setup_nodes()))
def test_config_yaml_equals_the_nodes_defaults(node):
    cfg = ROOT / "config" / f"{node}.yaml"
    if not cfg.exists():
        pytest.skip(f"{node} has no parameters file")
    module = importlib.import_module(setup_nodes()[node].split(":")[0])
    declared = {p.name: p.default for p in module.PARAMS}
    doc = yaml.safe_load(cfg.read_text())
    loaded = (doc.get(f"/**/{node}") or doc[node])["ros__parameters"]
    assert loaded == declared
