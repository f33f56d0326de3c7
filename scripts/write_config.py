"""Write config/<node>.yaml from a node's declared parameters (their defaults and descriptions).

    python scripts/write_config.py sim motion_controller ...

test/test_package.py checks that every config file equals its node's defaults,
so regenerate after changing a default in code.
"""
from __future__ import annotations

import ast
import importlib
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def nodes() -> dict:
    tree = ast.parse((ROOT / "setup.py").read_text())
    for n in tree.body:
        if isinstance(n, ast.Assign) and getattr(n.targets[0], "id", "") == "NODES":
            return ast.literal_eval(n.value)
    raise SystemExit("setup.py has no NODES")


def render(node: str, params) -> str:
    out = [f"# Parameters of the {node} node: ros2 run cmsoccer {node} --ros-args --params-file "
           f"config/{node}.yaml", "# Every value equals the node's built-in default (test/test_package.py "
           "checks it); copy and edit.",
           "# The key /**/<node> matches the node in any namespace (e.g. /yellow/robot_0/motion_controller).",
           f"/**/{node}:", "  ros__parameters:"]
    for p in params:
        v = p.default
        if isinstance(v, bool):
            text = "true" if v else "false"
        elif isinstance(v, (str, list, tuple)):
            text = json.dumps(list(v) if isinstance(v, tuple) else v)
        else:
            text = repr(v)
        rng = f" [{p.min}, {p.max}]" if p.min is not None else (f" ({'|'.join(p.choices)})" if p.choices else "")
        out += [f"    # {p.description}{rng}", f"    {p.name}: {text}"]
    return "\n".join(out) + "\n"


def main(argv):
    table = nodes()
    for node in argv or []:
        module = importlib.import_module(table[node].split(":")[0])
        (ROOT / "config" / f"{node}.yaml").write_text(render(node, module.PARAMS))
        print(f"wrote config/{node}.yaml")


if __name__ == "__main__":
    main(sys.argv[1:])
