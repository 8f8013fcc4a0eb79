"""Static checks of the sources, as ament's linter tests do for a ROS 2 package.

flake8 (pycodestyle + pyflakes, max line length 99 like ament_flake8) and docstrings
(flake8-docstrings / pydocstyle, pep257 convention like ament_pep257) over the library, the
benchmarks, the tests and the tools. The rules live in setup.cfg's [flake8] section, so
``.venv/bin/flake8`` from the repo root reports the same. Also: both package.xml files must
parse with catkin_pkg (which colcon and rosdep use), in format 3.
"""

import pathlib
import subprocess
import sys

import pytest

REPO = pathlib.Path(__file__).resolve().parent.parent
CHECKED = ['setup.py', 'lift_kinematics', 'bench', 'test', 'launch', *sorted(
    str(p.relative_to(REPO)) for p in (REPO / 'tools').glob('*.py'))]


def _flake8(*options):
    paths = [p for p in CHECKED if (REPO / p).exists()]
    result = subprocess.run(
        [sys.executable, '-m', 'flake8', *options, *paths],
        cwd=REPO, capture_output=True, text=True, timeout=300, stdin=subprocess.DEVNULL)
    assert result.returncode in (0, 1), result.stderr  # 1: findings; anything else: crash
    return result


@pytest.mark.linter
def test_flake8():
    result = _flake8('--extend-ignore=D')
    assert result.returncode == 0, f'flake8 found problems:\n{result.stdout}'


@pytest.mark.linter
def test_docstrings():
    result = _flake8('--select=D')
    assert result.returncode == 0, f'docstring problems (pep257):\n{result.stdout}'


@pytest.mark.linter
@pytest.mark.parametrize('package_xml, name', [
    ('package.xml', 'lift_kinematics'),
    ('lift_kinematics_interfaces/package.xml', 'lift_kinematics_interfaces'),
])
def test_package_xml(package_xml, name):
    from catkin_pkg.package import parse_package

    package = parse_package(REPO / package_xml)  # raises on an invalid manifest or e-mail
    package.validate()
    assert (package.name, package.package_format) == (name, 3)
