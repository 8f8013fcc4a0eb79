"""config/fastdds_lossy.xml: Fast DDS loads it without an error and it says what docs/node.md says.

The profile for a lossy network (docs/node.md, "Across hosts, on a lossy network"): the
default profiles of every participant, writer and reader, 100 ms heartbeats, 5 ms answers,
20 initial announcements 100 ms apart, one a second after that. A profile Fast DDS cannot
parse is ignored with an XMLPARSER error on stderr, and a process on it runs on the
defaults: a ROS process started on it must say no such error.
"""

import os
import subprocess
import sys
import xml.etree.ElementTree as ElementTree

from support.constants import REPO
from support.nodes import DOMAIN_ID

PROFILE = REPO / 'config' / 'fastdds_lossy.xml'
NS = '{http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles}'


def _ns(element, path):
    """Return ``path``'s duration under ``element`` in ns (sec and nanosec)."""
    found = element.find('/'.join(NS + part for part in path.split('/')))
    return (int(found.findtext(NS + 'sec', '0')) * 1_000_000_000
            + int(found.findtext(NS + 'nanosec', '0')))


def test_profile_values():
    """Default profiles of each kind, with the values docs/node.md gives."""
    profiles = ElementTree.parse(PROFILE).getroot().find(NS + 'profiles')
    kinds = {child.tag.removeprefix(NS): child for child in profiles}
    assert sorted(kinds) == ['data_reader', 'data_writer', 'participant']
    assert all(p.get('is_default_profile') == 'true' for p in kinds.values())
    writer, reader = kinds['data_writer'], kinds['data_reader']
    assert _ns(writer, 'times/heartbeatPeriod') == 100_000_000
    assert _ns(writer, 'times/nackResponseDelay') == 5_000_000
    assert _ns(reader, 'times/heartbeatResponseDelay') == 5_000_000
    discovery = kinds['participant'].find(f'{NS}rtps/{NS}builtin/{NS}discovery_config')
    assert _ns(discovery, 'leaseAnnouncement') == 1_000_000_000
    assert discovery.findtext(f'{NS}initialAnnouncements/{NS}count') == '20'
    assert _ns(discovery, 'initialAnnouncements/period') == 100_000_000
    assert 'config/fastdds_lossy.xml' in (REPO / 'docs' / 'node.md').read_text()


def test_fast_dds_loads_it():
    """An rclpy node with a publisher and a service starts on it; no XMLPARSER error."""
    script = ('import rclpy\nfrom std_msgs.msg import Float64\nfrom std_srvs.srv import Trigger\n'
              'rclpy.init()\nnode = rclpy.create_node("profile_check")\n'
              'node.create_publisher(Float64, "x", 10)\n'
              'node.create_service(Trigger, "y", lambda q, r: r)\n'
              'node.destroy_node()\nrclpy.shutdown()\nprint("started")\n')
    env = {**os.environ, 'FASTRTPS_DEFAULT_PROFILES_FILE': str(PROFILE),
           'ROS_DOMAIN_ID': str(DOMAIN_ID)}
    done = subprocess.run([sys.executable, '-c', script], env=env, capture_output=True,
                          text=True, timeout=60)
    assert done.returncode == 0 and done.stdout.strip() == 'started', done.stderr
    assert 'XMLPARSER' not in done.stderr and 'Error' not in done.stderr, done.stderr
