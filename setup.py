"""Packaging of lift_kinematics (ament_python): library, CLI and ROS 2 node."""

from glob import glob

from setuptools import setup

package_name = 'lift_kinematics'

setup(
    name=package_name,
    version='0.1.0',
    packages=[package_name],
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*.yaml')),
        ('share/' + package_name + '/urdf', glob('urdf/*.urdf')),
        ('share/' + package_name + '/launch', glob('launch/*.launch.py')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='lift_kinematics maintainers',
    maintainer_email='lift-kinematics@users.noreply.github.com',
    description="Peters' ideal lift kinematics: closed-form jerk-limited lift motion.",
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'lift_kinematics_node = lift_kinematics.node_entry:main',
            'lift-kinematics = lift_kinematics.cli:main',
        ],
    },
)
