#!/usr/bin/env bash
# Set up (quick when already done), then run the MuJoCo car and the lift node following it on
# its clock, as launch/sim.launch.py does (there is no ros2 launch in the PyPI set-up):
#
#   tools/run_sim.sh [OPTIONS] [-- LIFT NODE ROS ARGUMENTS...]
#
#   --command trajectory|velocity  what the simulated drive follows: the lift node's
#                                  ~/joint_trajectory (default) or its ~/velocity_command
#   --node-name NAME               the lift node's name (default lift_kinematics)
#   --real-time-factor X           simulated seconds per wall second (default 1.0)
#   --lockstep                     the simulator waits for the lift node's commands
#   --print                        print the two command lines instead of running them
#   -h, --help                     this text
#
# lift_sim_node (node /lift_sim: /clock, /joint_states) follows the lift node's output; the
# lift node runs on config/lift_kinematics.yaml with -p use_sim_time:=true
# -p measured_joint_states:=/joint_states, only the output the drive follows on (a velocity
# drive: max_tracking_error 0.2 m), then the arguments after --. The parameters:
# docs/node.md, docs/ros2_control.md, or each executable's --help. SIGINT or SIGTERM stops
# both; so does either ending by itself, whose exit status is then the script's.
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
usage() { sed -n '2,/^set /p' "${BASH_SOURCE[0]}" | sed '$d; s/^# \{0,1\}//'; }
fail() { echo "run_sim.sh: $1 (tools/run_sim.sh --help)" >&2; exit 2; }

command=trajectory node_name=lift_kinematics rtf=1.0 lockstep=false print=false
while (($#)); do
  case $1 in
    --command|--node-name|--real-time-factor) (($# > 1)) || fail "$1 needs a value" ;;&
    --command) command=$2; shift 2 ;;
    --node-name) node_name=$2; shift 2 ;;
    --real-time-factor) rtf=$2; shift 2 ;;
    --lockstep) lockstep=true; shift ;;
    --print) print=true; shift ;;
    -h|--help) usage; exit 0 ;;
    --) shift; break ;;
    *) fail "unknown option $1" ;;
  esac
done
case $command in
  trajectory) follows=joint_trajectory other=velocity_command drive=() ;;
  velocity) follows=velocity_command other=joint_trajectory drive=(-p max_tracking_error:=0.2) ;;
  *) fail "--command is trajectory or velocity, not $command" ;;
esac

sim=("$ROOT/.venv/bin/lift_sim_node" --ros-args -r __node:=lift_sim
     -p "command:=$command" -p "real_time_factor:=$rtf" -p "lockstep:=$lockstep"
     -r "lift_kinematics/joint_trajectory:=/$node_name/joint_trajectory"
     -r "lift_kinematics/velocity_command:=/$node_name/velocity_command")
lift=("$ROOT/.venv/bin/lift_kinematics_node" --ros-args -r "__node:=$node_name"
      --params-file "$ROOT/config/lift_kinematics.yaml"
      -p use_sim_time:=true -p measured_joint_states:=/joint_states
      -p "publish_$follows:=true" -p "publish_$other:=false" "${drive[@]}" "$@")
if $print; then
  printf '%q ' "${sim[@]}"; echo
  printf '%q ' "${lift[@]}"; echo
  exit 0
fi

"$ROOT/tools/setup.sh" >&2
cd "$ROOT"
# The venv is a ROS prefix: let ament_index (get_package_share_directory) find it.
export AMENT_PREFIX_PATH="$ROOT/.venv${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}"
"${sim[@]}" & sim_pid=$!
"${lift[@]}" & lift_pid=$!
# SIGTERM: what both nodes take as SIGINT (a non-interactive shell starts its background
# commands with SIGINT ignored until they handle it).
stop() { kill -TERM "$sim_pid" "$lift_pid" 2>/dev/null || true; }
trap stop INT TERM
# Until one ends by itself (a trapped signal only interrupts the wait), then the other.
ended=
until [ -n "${ended:-}" ]; do
  status=0
  wait -n -p ended "$sim_pid" "$lift_pid" || status=$?
done
stop
for pid in "$sim_pid" "$lift_pid"; do
  if [ "$pid" != "$ended" ]; then
    wait "$pid" || { code=$?; [ "$status" -ne 0 ] || status=$code; }
  fi
done
exit "$status"
