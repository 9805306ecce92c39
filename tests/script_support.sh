# SPDX-License-Identifier: GPL-3.0-or-later
#
# Sourced by the tests' shell scripts (tests/openfoam, tests/calculix, tests/formats, tests/cli,
# tests/centerline), which then call begin_test_script.

# begin_test_script NAME USAGE FEWEST MOST ARGS...: sets `script` to NAME (the name the script's
# lines start with); unless it got FEWEST to MOST arguments (MOST "any": no limit), prints
# "usage: <script path> USAGE" and exits 2; then take_binary_and_work with its first two.
begin_test_script() {
  script=$1
  local usage=$2 fewest=$3 most=$4
  shift 4
  if (($# < fewest)) || { [[ $most != any ]] && (($# > most)); }; then
    echo "usage: $0 $usage" >&2
    exit 2
  fi
  take_binary_and_work "$1" "$2"
}

# fail MESSAGE...: "<script>: FAIL: MESSAGE" on stderr, exit 1.
fail() {
  echo "$script: FAIL: $*" >&2
  exit 1
}

# take_binary_and_work BINARY WORKDIR: sets `tubemesh` to the binary's absolute path (failing
# unless it is executable) and `work` to WORKDIR's, creating it.
take_binary_and_work() {
  tubemesh=$(readlink -f "$1")
  [[ -x $tubemesh ]] || fail "$tubemesh is not executable"
  mkdir -p "$2"
  work=$(cd "$2" && pwd)
}

# use_openfoam TOOL...: sources OpenFOAM's bashrc (OPENFOAM_BASHRC, default Debian's) unless
# OpenFOAM is set up already, and fails unless every TOOL is then on PATH.
use_openfoam() {
  if [[ -z ${WM_PROJECT_DIR:-} ]]; then
    # The Debian package's bashrc complains about helper scripts it lacks; it works regardless.
    set +eu
    # shellcheck disable=SC1090
    source "${OPENFOAM_BASHRC:-/usr/share/openfoam/etc/bashrc}" >/dev/null 2>&1
    set -eu
  fi
  local tool
  for tool in "$@"; do
    command -v "$tool" >/dev/null || fail "OpenFOAM's $tool is not on PATH"
  done
}
