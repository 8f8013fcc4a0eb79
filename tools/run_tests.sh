#!/usr/bin/env bash
# Set up (quick when already done), then run the whole test suite from the repo root.
#   tools/run_tests.sh --quick    the quick lane: the in-process tests (test/plan, test/car,
#                                 test/ride, test/sim, test/bags, test/ros, test/test_cli.py), no node
#                                 started, under a minute
# Extra arguments go to pytest, e.g.  tools/run_tests.sh -m 'not linter' -x test/e2e/test_node.py
# The test files run on LIFT_TEST_WORKERS pytest-xdist workers (default 2, one a core here),
# each file whole on one worker (its module fixtures, the nodes they start, are shared by its
# tests); -n 0 as an argument runs them in this process, one after another.
# Exit code: pytest's, except that "no tests collected" (pytest's 5) is a failure too.
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
"$ROOT/tools/setup.sh"
cd "$ROOT"
# Tests that start nodes keep DDS on loopback and in a domain of their own: 70-79 are this
# project's; the pid spreads runs started side by side over them. test/conftest.py takes
# LIFT_TEST_DOMAIN_ID (set it to choose) and adds 10 per worker (80-89 for the second); the
# user's ROS_DOMAIN_ID is not used for tests.
export LIFT_TEST_DOMAIN_ID="${LIFT_TEST_DOMAIN_ID:-$((70 + $$ % 10))}"
export ROS_DOMAIN_ID="$LIFT_TEST_DOMAIN_ID"
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
echo "run_tests: ROS_DOMAIN_ID=$ROS_DOMAIN_ID ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST"
export AMENT_PREFIX_PATH="$ROOT/.venv${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}"
QUICK_LANE=(test/plan test/ride test/car test/sim test/bags test/ros test/test_cli.py)
if [ "${1:-}" = --quick ]; then
  shift
  set -- "${QUICK_LANE[@]}" "$@"
fi
status=0
"$ROOT/.venv/bin/python" -m pytest -q -ra -n "${LIFT_TEST_WORKERS:-2}" --dist loadfile "$@" \
  || status=$?
if [ "$status" -eq 5 ]; then
  echo "run_tests: pytest collected no tests: counted as a failure" >&2
  exit 1
fi
exit "$status"
