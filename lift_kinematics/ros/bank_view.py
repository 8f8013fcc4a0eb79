"""RViz of a bank of lifts: each lift's shaft frame placed beside the others, one view.

``launch/bank.launch.py`` with ``rviz:=true`` gives lift i (1..N) the ``frame_id``
:func:`shaft_frame` (its messages' and markers' frame), a static transform ``world`` ->
that frame at x = (i - 1) * spacing (m, REP 103: x forward, z up, the shafts side by side
along x), and RViz on the configuration :func:`bank_rviz` returns: fixed frame ``world``,
a grid, the transforms, and one MarkerArray display per lift on its ``~/markers`` (QoS as
the node publishes them: reliable, volatile, keep last 10). ``config/bank.rviz`` is its
output for the launch's default 4 lifts at 3 m, for RViz opened by hand.
"""

import math

import yaml

WORLD_FRAME = 'world'
DEFAULT_SPACING_M = 3.0  # m between neighbouring shafts' axes: a car of 1.6 m plus its shaft
DEFAULT_LIFTS = 4


def lift_namespace(number: int) -> str:
    """Return the namespace of lift ``number`` (1..N): ``lift_<number>``."""
    return f'lift_{number}'


def shaft_frame(number: int) -> str:
    """Return lift ``number``'s shaft frame in a bank view: ``lift_<number>_shaft``."""
    return f'{lift_namespace(number)}_shaft'


def shaft_offset(number: int, spacing: float) -> float:
    """Return lift ``number``'s shaft x in ``world`` (m): (number - 1) * ``spacing``."""
    return (number - 1) * spacing


def checked_spacing(text: str) -> float:
    """Return the launch argument ``spacing`` (m) as a float, or raise ValueError saying why."""
    try:
        spacing = float(text)
    except ValueError:
        spacing = math.nan
    if not (math.isfinite(spacing) and spacing > 0.0):
        raise ValueError(f'spacing must be a finite distance > 0 m, not {text!r}')
    return spacing


def _markers_display(number: int, node_name: str) -> dict:
    return {
        'Class': 'rviz_default_plugins/MarkerArray', 'Enabled': True,
        'Name': lift_namespace(number), 'Namespaces': {},
        'Topic': {'Depth': 10, 'Durability Policy': 'Volatile', 'History Policy': 'Keep Last',
                  'Reliability Policy': 'Reliable',
                  'Value': f'/{lift_namespace(number)}/{node_name}/markers'},
        'Value': True}


def bank_rviz(lifts: int, spacing: float, node_name: str) -> dict:
    """Return the RViz configuration (a dict, as RViz's YAML) of a bank of ``lifts`` lifts.

    :param spacing: m between neighbouring shafts (the view's focal point is the bank's
        middle, at 10 m up)
    :param node_name: every lift's node name (its namespace tells them apart)
    """
    displays = [
        {'Class': 'rviz_default_plugins/Grid', 'Enabled': True, 'Name': 'Grid',
         'Plane': 'XY', 'Plane Cell Count': 20, 'Cell Size': 1, 'Reference Frame': WORLD_FRAME,
         'Value': True},
        {'Class': 'rviz_default_plugins/TF', 'Enabled': True, 'Name': 'TF',
         'Show Names': True, 'Show Axes': True, 'Value': True},
        *(_markers_display(number, node_name) for number in range(1, lifts + 1))]
    return {
        'Panels': [{'Class': 'rviz_common/Displays', 'Name': 'Displays'}],
        'Visualization Manager': {
            'Class': '', 'Displays': displays, 'Enabled': True,
            'Global Options': {'Fixed Frame': WORLD_FRAME, 'Frame Rate': 30,
                               'Background Color': '48; 48; 48'},
            'Tools': [{'Class': 'rviz_default_plugins/MoveCamera'},
                      {'Class': 'rviz_default_plugins/Select'}],
            'Views': {'Current': {
                'Class': 'rviz_default_plugins/Orbit', 'Name': 'Current View',
                'Distance': 40.0 + 2.0 * shaft_offset(lifts, spacing),
                'Focal Point': {'X': shaft_offset(lifts, spacing) / 2.0, 'Y': 0.0, 'Z': 10.0},
                'Pitch': 0.2, 'Yaw': 4.71, 'Target Frame': '<Fixed Frame>'}}},
    }


def bank_rviz_text(lifts: int, spacing: float, node_name: str) -> str:
    """Return :func:`bank_rviz` as the YAML text of an ``.rviz`` file."""
    head = (f'# RViz of a bank of {lifts} lifts, shafts {spacing:g} m apart along x: '
            'written by lift_kinematics.ros.bank_view (launch/bank.launch.py rviz:=true)\n')
    return head + yaml.safe_dump(bank_rviz(lifts, spacing, node_name), sort_keys=False)
