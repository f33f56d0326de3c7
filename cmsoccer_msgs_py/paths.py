"""Where the package's installed files are (config/), installed or in a source checkout."""
from __future__ import annotations

from pathlib import Path


def share_dir() -> Path:
    """share/cmsoccer from the ament index, else the source tree's root."""
    try:
        from ament_index_python.packages import get_package_share_directory
        return Path(get_package_share_directory("cmsoccer"))
    except (ImportError, LookupError, ValueError):
        return Path(__file__).resolve().parents[1]


def config_file(name: str) -> Path:
    return share_dir() / "config" / name
