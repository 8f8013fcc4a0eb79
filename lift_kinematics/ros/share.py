"""The installed share directory of a ROS package, found as ament_index finds it.

No rclpy and no rosbags: the simulator and the bag tools look up their packages' files with it
before anything heavy loads.
"""

import os
import pathlib
import sys


def share_directory(package):
    """Return the installed share directory of ``package``, or None if it is not installed.

    Looks in every prefix of AMENT_PREFIX_PATH, then in this interpreter's prefix (the venv
    is a ROS prefix), as ament_index does for an installed package.
    """
    prefixes = [p for p in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep) if p]
    for prefix in prefixes + [sys.prefix]:
        candidate = pathlib.Path(prefix, 'share', package)
        if (candidate / 'package.xml').is_file():
            return candidate
    return None
