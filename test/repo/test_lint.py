"""Static checks of the sources, as ament's linter tests do for a ROS 2 package.

flake8 (pycodestyle + pyflakes, max line length 99 like ament_flake8) and docstrings
(flake8-docstrings / pydocstyle, pep257 convention like ament_pep257) over the library, the
benchmarks, the tests and the tools. The rules live in setup.cfg's [flake8] section, so
``.venv/bin/flake8`` from the repo root reports the same. Also: both package.xml files must
parse with catkin_pkg (which colcon and rosdep use), in format 3. And the package's rooms by
tier: import-linter's contracts in setup.cfg's [importlinter] sections (cli > sim | bags >
ros > car > plan | ride, arrows only downward; no ROS below ros/; numpy alone under plan/,
numpy and scipy under ride/), with a copy of the package that breaks them to show the check
can fail. And static types: mypy (pinned, configured in setup.cfg's [mypy] section) over the
paths in TYPED.
"""

import os
import pathlib
import shutil
import subprocess
import sys

import pytest
from support.constants import REPO

CHECKED = ['setup.py', 'lift_kinematics', 'bench', 'test', 'launch', 'examples', *sorted(
    str(p.relative_to(REPO)) for p in (REPO / 'tools').glob('*.py'))]
# What mypy checks: the rooms whose public functions are annotated.
TYPED = ['lift_kinematics/plan', 'lift_kinematics/car']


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
def test_mypy():
    result = subprocess.run(
        [sys.executable, '-m', 'mypy', *TYPED], cwd=REPO, capture_output=True, text=True,
        timeout=600, stdin=subprocess.DEVNULL)
    assert result.returncode in (0, 1), result.stdout + result.stderr  # 1: type errors
    assert result.returncode == 0, f'mypy found type errors:\n{result.stdout}'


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


def _lint_imports(package_parent):
    """Run import-linter on the lift_kinematics package found under ``package_parent``."""
    env = dict(os.environ, PYTHONPATH=str(package_parent))
    result = subprocess.run(
        [str(pathlib.Path(sys.executable).with_name('lint-imports')), str(REPO / 'setup.cfg'),
         '--no-cache'],
        cwd=package_parent, env=env, capture_output=True, text=True, timeout=300,
        stdin=subprocess.DEVNULL)
    assert result.returncode in (0, 1), result.stderr  # 1: a contract broken; else: crash
    return result


@pytest.mark.linter
def test_rooms_import_only_downward():
    result = _lint_imports(REPO)
    assert result.returncode == 0, f'import-linter found a broken contract:\n{result.stdout}'
    assert 'Contracts: 4 kept, 0 broken.' in result.stdout, result.stdout


@pytest.mark.linter
@pytest.mark.parametrize('module, line, broken', [
    ('plan/floors.py', 'from lift_kinematics.car import door', [
        'lift_kinematics.plan is not allowed to import lift_kinematics.car: '
        '- lift_kinematics.plan.floors -> lift_kinematics.car.door']),
    ('car/ratings.py', 'from lift_kinematics.ros import qos', [
        'lift_kinematics.car is not allowed to import lift_kinematics.ros: '
        '- lift_kinematics.car.ratings -> lift_kinematics.ros.qos',
        'lift_kinematics.car is not allowed to import rclpy']),
    ('sim/car.py', 'from lift_kinematics.bags import reindex', [
        'lift_kinematics.sim is not allowed to import lift_kinematics.bags: '
        '- lift_kinematics.sim.car -> lift_kinematics.bags.reindex',
        'lift_kinematics.sim.car is not allowed to import rosbags']),
    ('car/door.py', 'import rclpy', [
        'lift_kinematics.car is not allowed to import rclpy: '
        '- lift_kinematics.car.door -> rclpy']),
    ('plan/move.py', 'import ruckig', [
        'lift_kinematics.plan is not allowed to import ruckig: '
        '- lift_kinematics.plan.move -> ruckig']),
    ('plan/journey.py', 'import scipy', [
        'lift_kinematics.plan is not allowed to import scipy: '
        '- lift_kinematics.plan.journey -> scipy']),
    ('ride/runs.py', 'from lift_kinematics.plan import journey', [
        'lift_kinematics.ride is not allowed to import lift_kinematics.plan: '
        '- lift_kinematics.ride.runs -> lift_kinematics.plan.journey']),
    ('ride/figures.py', 'import rclpy', [
        'lift_kinematics.ride is not allowed to import rclpy: '
        '- lift_kinematics.ride.figures -> rclpy']),
])
def test_an_import_against_the_rooms_fails(tmp_path, module, line, broken):
    """A copy of the package with one forbidden import breaks the contracts it goes against."""
    shutil.copytree(REPO / 'lift_kinematics', tmp_path / 'lift_kinematics',
                    ignore=shutil.ignore_patterns('__pycache__', '*.so'))
    with open(tmp_path / 'lift_kinematics' / module, 'a') as source:
        source.write(f'{line}  # noqa\n')
    result = _lint_imports(tmp_path)
    assert result.returncode == 1, result.stdout
    kept = 4 - len(broken)
    assert f'Contracts: {kept} kept, {len(broken)} broken.' in result.stdout, result.stdout
    words = ' '.join(result.stdout.split())  # the report pads its lists with spaces
    for finding in broken:
        assert finding in words, result.stdout
