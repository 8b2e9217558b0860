#!/usr/bin/env bash
# Run a command with an isolated ROS 2 environment: a domain id of its own, discovery
# limited to this machine, logs and HOME in a temporary folder that is removed afterwards.
set -u
tmp=$(mktemp -d -t newton_euler_ros.XXXXXX)
export ROS_DOMAIN_ID=${ROS_DOMAIN_ID:-$(( ($$ % 90) + 10 ))}
export ROS_AUTOMATIC_DISCOVERY_RANGE=${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}
export ROS_LOG_DIR=${ROS_LOG_DIR:-$tmp/log}
export NUMBA_CACHE_DIR=${NUMBA_CACHE_DIR:-$PWD/.venv/numba_cache}
export REAL_HOME=${HOME:-/root}
export HOME=$tmp/home
export PYTHONDONTWRITEBYTECODE=1
mkdir -p "$ROS_LOG_DIR" "$HOME"
"$@"
rc=$?
rm -rf "$tmp"
exit $rc
