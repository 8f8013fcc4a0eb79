"""docs/files.md is the map of the package: every module is on it, every path on it exists."""

import re

from support.constants import REPO

PACKAGE = REPO / 'lift_kinematics'
MAP = (REPO / 'docs' / 'files.md').read_text()
# Paths the map names, in backquotes: `plan/journey.py`, `lift_kinematics/cli.py`, `config/`.
NAMED = set(re.findall(
    r'`((?:lift_kinematics/)?[a-z0-9_]+/[A-Za-z0-9_./]*|lift_kinematics/[a-z_]+\.py)`', MAP))


def _on_map(relative):
    """Return whether the module at ``relative`` (to the package) is named on the map."""
    return relative in NAMED or f'lift_kinematics/{relative}' in NAMED


def test_every_module_is_on_the_map():
    """Each module and C source of the package has its line (package faces excepted)."""
    modules = sorted(str(p.relative_to(PACKAGE)) for p in PACKAGE.rglob('*')
                     if p.suffix in ('.py', '.c') and p.name != '__init__.py'
                     and '__pycache__' not in p.parts)
    missing = [m for m in modules if not _on_map(m)]
    assert not missing, f'docs/files.md does not name: {missing}'


def test_every_room_is_on_the_map():
    """Each subpackage (a room) has its line."""
    rooms = sorted(p.name for p in PACKAGE.iterdir() if (p / '__init__.py').is_file())
    assert [room for room in rooms if f'lift_kinematics/{room}/' not in NAMED] == []


def test_every_path_on_the_map_exists():
    """Nothing on the map is gone: each named path is a file or folder of the repository."""
    gone = [path for path in sorted(NAMED) if not (
        (REPO / path).exists() or (PACKAGE / path).exists())]
    assert not gone, f'docs/files.md names paths that do not exist: {gone}'
