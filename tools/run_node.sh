#!/usr/bin/env bash
# Set up (quick when already done), then run the lift_kinematics node on
# config/lift_kinematics.yaml. Extra arguments go to the node, e.g.
#   tools/run_node.sh -p max_velocity:=1.6 -r __node:=car_2
# (they follow --ros-args, so they are ROS arguments; pass node-specific non-ROS arguments
# after --ros-args ... --).
#
# The user's ROS_DOMAIN_ID / ROS_AUTOMATIC_DISCOVERY_RANGE are left alone; to keep the node
# on this machine: export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST ROS_DOMAIN_ID=<0-101>.
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
"$ROOT/tools/setup.sh" >&2
cd "$ROOT"
# The venv is a ROS prefix: let ament_index (get_package_share_directory) find it.
export AMENT_PREFIX_PATH="$ROOT/.venv${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}"
exec "$ROOT/.venv/bin/lift_kinematics_node" --ros-args \
  --params-file "$ROOT/config/lift_kinematics.yaml" "$@"
