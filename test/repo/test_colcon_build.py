"""`colcon build` (colcon from PyPI) builds both packages against the venv's ROS wheels.

The repository root is the ament_python package ``lift_kinematics`` and the ament_cmake
package ``lift_kinematics_interfaces`` is nested inside it. colcon's crawler stops at the
first package it finds, so it never looks inside a package's folder: a workspace holding
this repo as ``src/lift_kinematics`` must name both base paths::

    colcon build --base-paths src/lift_kinematics src/lift_kinematics/lift_kinematics_interfaces

These tests copy the two packages' sources into that layout in a temporary workspace and
run exactly that, with the venv (``sys.prefix``) as the only ROS prefix, as a user whose
ROS comes from PyPI would. No node is started; the only ROS call serialises a message.
Also: colcon never picks up third_party/rmf_lift_msgs (the copy tools/setup.sh builds into the
venv), which a COLCON_IGNORE keeps out of its way.
"""

import os
import pathlib
import shutil
import subprocess
import sys

import pytest
from support.constants import REPO

VENV = pathlib.Path(sys.prefix)
COLCON = VENV / 'bin' / 'colcon'
# What a checkout of the repo holds for the two packages (tests, tools and docs stay out).
PACKAGE_SOURCES = ['package.xml', 'setup.py', 'setup.cfg', 'resource', 'config', 'urdf',
                   'launch', 'lift_kinematics', 'lift_kinematics_interfaces']
# (*.so: the editable install's build of lift_kinematics.plan._quick_plan; colcon builds its own.)
IGNORED = shutil.ignore_patterns('__pycache__', '*.egg-info', 'build', 'install', 'log', '*.so')
BASE_PATHS = ['src/lift_kinematics', 'src/lift_kinematics/lift_kinematics_interfaces']


def _venv_env():
    """Environment of a shell that uses only the venv as its ROS installation."""
    env = {key: value for key, value in os.environ.items()
           if key not in ('PYTHONPATH', 'COLCON_PREFIX_PATH', 'COLCON_DEFAULTS_FILE',
                          'COLCON_HOME')}
    env.update(
        PATH=f"{VENV / 'bin'}{os.pathsep}{env.get('PATH', '')}",
        VIRTUAL_ENV=str(VENV),
        AMENT_PREFIX_PATH=str(VENV),
        CMAKE_PREFIX_PATH=str(VENV),
        ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST',
        ROS_DOMAIN_ID=env.get('ROS_DOMAIN_ID', '74'),
        # One compiler at a time (colcon-cmake would run make -j<cores>): the tests beside
        # this file (the other pytest-xdist worker) keep a core.
        MAKEFLAGS='-j1',
    )
    return env


@pytest.fixture(scope='module')
def workspace(tmp_path_factory):
    """Make a colcon workspace whose src/lift_kinematics is a copy of the repo's packages."""
    if not COLCON.exists():
        pytest.fail(f'{COLCON} is missing: run tools/setup.sh (it installs colcon)')
    ws = tmp_path_factory.mktemp('colcon_ws')
    src = ws / 'src' / 'lift_kinematics'
    src.mkdir(parents=True)
    for name in PACKAGE_SOURCES:
        source = REPO / name
        if source.is_dir():
            shutil.copytree(source, src / name, ignore=IGNORED)
        else:
            shutil.copy2(source, src / name)
    return ws


@pytest.fixture(scope='module')
def colcon_build(workspace):
    """Run `colcon build` once in the workspace; return the completed process."""
    result = subprocess.run(
        [str(COLCON), 'build', '--base-paths', *BASE_PATHS,
         '--event-handlers', 'console_direct-', 'console_cohesion+',
         '--cmake-args', '-DBUILD_TESTING=OFF'],
        cwd=workspace, env=_venv_env(), capture_output=True, text=True, timeout=600,
        stdin=subprocess.DEVNULL)
    return result


def test_colcon_discovers_both_packages(workspace):
    result = subprocess.run(
        [str(COLCON), 'list', '--base-paths', *BASE_PATHS],
        cwd=workspace, env=_venv_env(), capture_output=True, text=True, timeout=120,
        stdin=subprocess.DEVNULL, check=True)
    types = dict(line.split('\t')[::2] for line in result.stdout.splitlines())
    assert types == {'lift_kinematics': '(ros.ament_python)',
                     'lift_kinematics_interfaces': '(ros.ament_cmake)'}


def test_colcon_ignores_the_rmf_lift_msgs_copy(tmp_path):
    """Colcon skips third_party/rmf_lift_msgs (its COLCON_IGNORE), and finds it without that.

    tools/setup.sh builds that copy for a venv; with a full ROS install colcon must not build
    it over ros-jazzy-rmf-lift-msgs, even when told to crawl the folder.
    """
    source = REPO / 'third_party' / 'rmf_lift_msgs'
    unmarked = tmp_path / 'unmarked' / 'rmf_lift_msgs'
    shutil.copytree(source, unmarked, ignore=shutil.ignore_patterns('COLCON_IGNORE'))
    found = {}
    for base in (REPO / 'third_party', source, unmarked.parent):
        result = subprocess.run(
            [str(COLCON), 'list', '--base-paths', str(base)], cwd=tmp_path, env=_venv_env(),
            capture_output=True, text=True, timeout=120, stdin=subprocess.DEVNULL, check=True)
        found[base] = result.stdout.split()
    assert found == {REPO / 'third_party': [], source: [],
                     unmarked.parent: ['rmf_lift_msgs', str(unmarked), '(ros.ament_cmake)']}


def test_colcon_build_succeeds(colcon_build):
    assert colcon_build.returncode == 0, colcon_build.stdout + colcon_build.stderr
    assert 'Summary: 2 packages finished' in colcon_build.stdout


def test_install_tree_holds_interfaces_and_node(workspace, colcon_build):
    assert colcon_build.returncode == 0, colcon_build.stdout + colcon_build.stderr
    install = workspace / 'install'
    site = f'lib/python{sys.version_info.major}.{sys.version_info.minor}/site-packages'
    iface = install / 'lift_kinematics_interfaces' / site / 'lift_kinematics_interfaces'
    for module in ('srv/_plan_journey.py', 'msg/_lift_reference.py', 'msg/_journey.py'):
        assert (iface / module).is_file(), module
    assert list(iface.glob('*__rosidl_typesupport_c*.so')), 'no compiled type support'
    node = install / 'lift_kinematics' / 'lib' / 'lift_kinematics' / 'lift_kinematics_node'
    assert node.is_file() and os.access(node, os.X_OK)
    assert (install / 'lift_kinematics' / 'lib' / 'lift_kinematics' / 'lift-kinematics').is_file()
    share = install / 'lift_kinematics' / 'share'
    assert (share / 'ament_index' / 'resource_index' / 'packages' / 'lift_kinematics').is_file()
    for data in ('config/lift_kinematics.yaml', 'config/controllers.yaml', 'urdf/lift_car.urdf',
                 'launch/lift_kinematics.launch.py'):
        assert (share / 'lift_kinematics' / data).is_file(), data


def test_sourced_install_tree_is_used(workspace, colcon_build):
    """After `source install/setup.bash`, Python takes both packages from the install tree."""
    assert colcon_build.returncode == 0, colcon_build.stdout + colcon_build.stderr
    probe = (
        'import lift_kinematics, lift_kinematics_interfaces.msg as m\n'
        'import lift_kinematics.plan._quick_plan as quick\n'
        'from ament_index_python.packages import get_package_share_directory as share\n'
        'from rclpy.serialization import deserialize_message, serialize_message\n'
        'data = serialize_message(m.LiftReference(journey_id=3, velocity=-1.25))\n'
        'back = deserialize_message(data, m.LiftReference)\n'
        'assert (back.journey_id, back.velocity) == (3, -1.25), back\n'
        'print(lift_kinematics.__file__)\n'
        'print(quick.__file__)\n'
        'print(m.__file__)\n'
        "print(share('lift_kinematics'))\n"
    )
    result = subprocess.run(
        ['bash', '-c', 'source install/setup.bash && exec python -c "$0"', probe],
        cwd=workspace, env=_venv_env(), capture_output=True, text=True, timeout=120,
        stdin=subprocess.DEVNULL)
    assert result.returncode == 0, result.stdout + result.stderr
    paths = result.stdout.split()
    assert len(paths) == 4, result.stdout
    for path in paths:
        assert pathlib.Path(path).is_relative_to(workspace / 'install'), path
