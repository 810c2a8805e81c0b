# Sourced by the project's scripts: the environment catkin, roslaunch and rostest need on Debian 12.
# Debian's python3 must come first: a pyenv python3 earlier on PATH lacks the ROS modules and breaks catkin.
export PATH="/usr/bin:/bin:/usr/sbin:/sbin:${PATH}"
# Runs and tests must not depend on the machine's host name resolving.
export ROS_HOSTNAME=localhost
GH_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
GH_BUILD="${GH_BUILD_DIR:-${GH_ROOT}/build}"
export GH_ROOT GH_BUILD

gh_configure_and_build() {
  # Configure once (or again when CMakeLists.txt changed), then build the given targets.
  mkdir -p "$GH_BUILD"
  cmake -S "$GH_ROOT" -B "$GH_BUILD" -DPYTHON_EXECUTABLE=/usr/bin/python3 >"$GH_BUILD/configure.log" 2>&1 || {
    cat "$GH_BUILD/configure.log" >&2
    echo "[build] cmake configure failed (log: $GH_BUILD/configure.log)" >&2
    return 1
  }
  local target
  for target in "$@"; do
    cmake --build "$GH_BUILD" --target "$target" -- -j"$(nproc)" || return 1
  done
}

gh_source_devel() {
  # setup.bash reads unset variables; keep `set -u` callers working.
  set +u
  # shellcheck disable=SC1091
  source "$GH_BUILD/devel/setup.bash"
  set -u
}
