"""bench/match.py: --team k=v reaches launch.sh as --team k:=v; a name the team node does
not declare is refused before any match starts, and so is one without '=' (launch.sh too)."""
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "bench"))

import match  # noqa: E402

from cmsoccer_control.team_node import PARAMS  # noqa: E402

KNOWN = {p.name for p in PARAMS}


def test_team_overrides_become_launch_arguments():
    assert match.team_args(["pressers=3", "clear_radius=0.7"], KNOWN) == [
        "--team", "pressers:=3", "--team", "clear_radius:=0.7"]
    assert match.team_args([], KNOWN) == []


@pytest.mark.parametrize("bad", ["presers=3", "selector=paper", "team=blue", "pressers", "pressers=",
                                 "pressers==3"])
def test_a_bad_override_is_refused(bad):
    with pytest.raises(SystemExit, match="--team"):
        match.team_args([bad], KNOWN)


@pytest.mark.parametrize("bad", ["pressers", "pressers:=", "pressers:==3"])
def test_launch_refuses_a_team_argument_without_a_value(bad):
    out = subprocess.run([str(ROOT / "launch.sh"), "--team", bad], capture_output=True, text=True)
    assert out.returncode == 2 and "NAME:=VALUE" in out.stderr


def test_launch_refuses_the_selector_as_a_team_argument():
    out = subprocess.run([str(ROOT / "launch.sh"), "--team", "selector:=always_shoot"], capture_output=True, text=True)
    assert out.returncode == 2 and "--selector" in out.stderr


def test_launch_refuses_the_team_colour_as_a_team_argument():
    # the controllers and the radio bridge drive /yellow/...: a blue team node would command nobody
    out = subprocess.run([str(ROOT / "launch.sh"), "--team", "team:=blue"], capture_output=True, text=True)
    assert out.returncode == 2 and "plays yellow" in out.stderr
