#!/usr/bin/env bash
# Set up (quick when already done), then run the lift_kinematics node on
# config/lift_kinematics.yaml:
#
#   tools/run_node.sh [-h | --help] [ROS ARGUMENTS...]
#
# The arguments follow the node's --ros-args, after the config: parameters (-p NAME:=VALUE,
# --params-file FILE; the last to name a parameter counts), remaps (-r __node:=car_2 for a
# second lift, -r __ns:=/bank_a), --log-level LEVEL; e.g.
#   tools/run_node.sh -p max_velocity:=1.6 -r __node:=car_2
# The parameters are described in docs/node.md#parameters and config/lift_kinematics.yaml,
# and listed by .venv/bin/lift_kinematics_node --help (after the set-up).
#
# The user's ROS_DOMAIN_ID / ROS_AUTOMATIC_DISCOVERY_RANGE are left alone; to keep the node
# on this machine: export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST ROS_DOMAIN_ID=<0-101>.
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
for argument in "$@"; do
  case $argument in
    -h|--help) sed -n '2,/^set /p' "${BASH_SOURCE[0]}" | sed '$d; s/^# \{0,1\}//'; exit 0 ;;
  esac
done
"$ROOT/tools/setup.sh" >&2
cd "$ROOT"
# The venv is a ROS prefix: let ament_index (get_package_share_directory) find it.
export AMENT_PREFIX_PATH="$ROOT/.venv${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}"
exec "$ROOT/.venv/bin/lift_kinematics_node" --ros-args \
  --params-file "$ROOT/config/lift_kinematics.yaml" "$@"
