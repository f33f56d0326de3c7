"""The shared node main(): the scheduling a node takes from launch.sh (CMSOCCER_SCHED)."""
from __future__ import annotations

import os

from cmsoccer_msgs_py import runner


def test_no_or_empty_sched_changes_nothing(monkeypatch, capsys):
    before = os.sched_getscheduler(0)
    for value in (None, ""):
        if value is None:
            monkeypatch.delenv("CMSOCCER_SCHED", raising=False)
        else:
            monkeypatch.setenv("CMSOCCER_SCHED", value)
        runner._apply_sched("test")
    assert os.sched_getscheduler(0) == before
    assert capsys.readouterr().err == ""


def test_a_bad_sched_is_reported_and_the_node_runs_on(monkeypatch, capsys):
    before = os.sched_getscheduler(0)
    for value in ("rr:10", "fifo:x", "fifo:1000"):
        monkeypatch.setenv("CMSOCCER_SCHED", value)
        runner._apply_sched("test")   # no exception
        assert f"CMSOCCER_SCHED={value} not applied" in capsys.readouterr().err
    assert os.sched_getscheduler(0) == before
