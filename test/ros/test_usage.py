"""``--help`` of both executables, written from their tables (ros/usage.py), in process."""

from lift_kinematics.car.parameters import PARAMETERS
from lift_kinematics.ros.usage import usage, WIDTH


def test_the_usage_lists_every_parameter_with_type_unit_default_and_rules():
    text = usage('lift_kinematics_node', 'A lift.', 'lift_kinematics', PARAMETERS,
                 'docs/node.md#parameters')
    lines = text.splitlines()
    assert lines[0] == 'usage: lift_kinematics_node [-h] [--ros-args ROS_ARGUMENT ...]'
    assert 'node name: lift_kinematics' in lines
    assert all(len(line) <= WIDTH for line in lines)
    joined = ' '.join(line.strip() for line in lines)
    assert 'max_velocity (double, m/s, default 2.5; > 0, ≤ 100): v: the rated speed' in joined
    assert "initial_floor (string, default G): floor the car rests at" in joined
    assert "floor_names (string_array, default [B1, G, '1', '2'," in joined
    assert 'publish_markers (bool, default true): publish ~/markers' in joined
    assert "rmf_lift_name (string, default ''): the lift's name" in joined
    assert [line.split(' (')[0].strip() for line in lines
            if line.startswith('  ') and not line.startswith(('   ', '  -'))] == list(PARAMETERS)
