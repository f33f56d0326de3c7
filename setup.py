"""ament_python package cmsoccer: `colcon build` puts every node in lib/cmsoccer."""
from glob import glob

from setuptools import find_packages, setup

PACKAGE = "cmsoccer"

# One console script per node: `ros2 run cmsoccer <name>`.
NODES = {
    "sim": "cmsoccer_sim.sim_node:main",
    "vision_tracker": "cmsoccer_control.vision_tracker_node:main",
    "ball_filter": "cmsoccer_control.ball_filter_node:main",
    "motion_controller": "cmsoccer_control.motion_controller_node:main",
    "radio_bridge": "cmsoccer_control.radio_bridge_node:main",
    "team": "cmsoccer_control.team_node:main",
    "bag_recorder": "cmsoccer_control.bag_recorder_node:main",
    "bag_player": "cmsoccer_control.bag_player_node:main",
}

# Command-line tools that are not nodes.
TOOLS = {
    "report": "cmsoccer_sim.report:main",
}

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(include=["cmsoccer_control*", "cmsoccer_sim*", "cmsoccer_msgs_py*"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/config", sorted(glob("config/*.yaml"))),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="cmsoccer developers",
    maintainer_email="dev@cmsoccer.invalid",
    description="CMUnited-98 motion control as a ROS 2 Jazzy node graph",
    license="Apache-2.0",
    entry_points={"console_scripts": [f"{k} = {v}" for k, v in {**NODES, **TOOLS}.items()]},
)
