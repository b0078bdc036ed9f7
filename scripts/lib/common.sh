# Sourced by the user-facing scripts: PATH for Debian's ROS Python, build quietly (the log is
# kept and shown on failure), and the workspace environment.
export PATH=/usr/bin:/bin:/usr/sbin:/sbin:$PATH
export PYENV_VERSION=system
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
ws="$root/catkin_ws"

orchard_build_quietly() {
  mkdir -p "$ws/logs"
  local log="$ws/logs/scripts_build.log"
  if ! "$root/scripts/build" > "$log" 2>&1; then
    tail -n 60 "$log" >&2
    echo "$(basename "$0"): the build failed (full log: $log)" >&2
    exit 1
  fi
  set +u
  # shellcheck disable=SC1091
  source "$ws/devel/setup.bash"
  set -u
}
