"""Packaging of lift_kinematics (ament_python): library, CLI and ROS 2 node."""

from glob import glob

from setuptools import Extension, find_packages, setup

package_name = 'lift_kinematics'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(include=[package_name, package_name + '.*']),
    # plan_journey's quick path, compiled (plan/journey.py has the same function in Python).
    # No fused multiply-add may change a rounding: the two must agree to the bit.
    ext_modules=[Extension(f'{package_name}.plan._quick_plan',
                           [f'{package_name}/plan/_quick_plan.c'],
                           # the four-jerk moves, which _quick_plan.c includes
                           depends=[f'{package_name}/plan/_quick_four_jerk.c'],
                           extra_compile_args=['-ffp-contract=off'],
                           libraries=['m']),  # the four-jerk path's cbrt and sqrt
                 # arrival_times' loop (plan/arrival.py's _arrival_times_python is the
                 # reference): the same flags, for the same reason.
                 Extension(f'{package_name}.plan._quick_arrival',
                           [f'{package_name}/plan/_quick_arrival.c'],
                           extra_compile_args=['-ffp-contract=off'], libraries=['m'])],
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*.yaml') + glob('config/*.rviz')
         + glob('config/*.xml')),
        ('share/' + package_name + '/config/ride_limits', glob('config/ride_limits/*.yaml')),
        ('share/' + package_name + '/urdf', glob('urdf/*.urdf')),
        ('share/' + package_name + '/launch', glob('launch/*.launch.py')),
    ],
    install_requires=['setuptools'],
    zip_safe=False,
    maintainer='lift_kinematics maintainers',
    maintainer_email='lift-kinematics@users.noreply.github.com',
    description="Peters' ideal lift kinematics: closed-form jerk-limited lift motion.",
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'lift_kinematics_node = lift_kinematics.ros.entry:main',
            'lift_sim_node = lift_kinematics.sim.entry:main',
            'lift-kinematics = lift_kinematics.cli:main',
        ],
    },
)
