#!/usr/bin/env bash
# Installs what wetbridge needs, idempotently; quick when everything is there.
#   workflow/install.sh system   Debian packages (through sudo when not root)
#   workflow/install.sh venv     .venv with the pinned Python dependencies + wetbridge (editable)
#   workflow/install.sh openfoam build/openfoam/bin/interFoam, the patched interFoam that body-fitted
#                                DNS meshes need (workflow/openfoam/patch_interfoam.sh); never fails the install
#   workflow/install.sh native   the LIGGGHTS extension (fix wet/bridge) in build/
#   workflow/install.sh slurmtest as root only (CI): SLURM, munge, slurmdbd and MariaDB for tests/test_slurm.py,
#                                installed without starting their services (the test starts its own
#                                daemons); skipped for other users, whose test then skips with the reason
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
cd "$here"

APT_PACKAGES="openfoam liggghts libliggghts-dev liggghts-doc libopenmpi-dev openmpi-bin python3-venv cmake g++ make binutils"
SLURM_TEST_PACKAGES="slurm-wlm munge slurmdbd mariadb-server"

missing_packages() {
  local missing=""
  for p in "$@"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing="$missing $p"
  done
  echo "$missing"
}

slurmtest() {
  [ "$(id -u)" -eq 0 ] || return 0
  local missing
  missing=$(missing_packages $SLURM_TEST_PACKAGES)
  [ -z "$missing" ] && return 0
  echo "wetbridge: installing Debian packages for the SLURM test:$missing"
  # no service of these packages is started by the installation (the test starts its own daemons)
  local rc=/usr/sbin/policy-rc.d had_rc=0
  [ -e "$rc" ] && had_rc=1
  if [ "$had_rc" -eq 0 ]; then
    trap 'rm -f /usr/sbin/policy-rc.d' EXIT INT TERM
    printf '#!/bin/sh\nexit 101\n' > "$rc"; chmod 755 "$rc"
  fi
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends $missing
  [ "$had_rc" -eq 1 ] || { rm -f "$rc"; trap - EXIT INT TERM; }
  # under systemd, the services of the packages installed here are not enabled for the next boot
  if [ -d /run/systemd/system ]; then
    local p units=""
    for p in $missing; do
      case "$p" in
        slurm-wlm) units="$units slurmctld slurmd" ;;
        munge) units="$units munge" ;;
        slurmdbd) units="$units slurmdbd" ;;
        mariadb-server) units="$units mariadb" ;;
      esac
    done
    [ -z "$units" ] || systemctl disable $units > /dev/null 2>&1 || true
  fi
}

system() {
  local missing
  missing=$(missing_packages $APT_PACKAGES)
  [ -z "$missing" ] && return 0
  echo "wetbridge: installing Debian packages:$missing"
  local sudo=""
  [ "$(id -u)" -eq 0 ] || sudo="sudo"
  export DEBIAN_FRONTEND=noninteractive
  $sudo apt-get update -qq
  $sudo apt-get install -y -qq --no-install-recommends $missing
}

venv() {
  local stamp=.venv/.wetbridge-installed
  if [ -f "$stamp" ] && [ "$stamp" -nt requirements.txt ] && [ "$stamp" -nt pyproject.toml ]; then
    return 0
  fi
  echo "wetbridge: building .venv"
  [ -x .venv/bin/python ] || python3 -m venv .venv
  .venv/bin/python -m pip install -q --upgrade pip
  .venv/bin/python -m pip install -q -r requirements.txt
  .venv/bin/python -m pip install -q --no-deps --no-build-isolation -e .
  touch "$stamp"
}

openfoam() {
  # an unexpected interFoam build only disables mesh_type bodyfitted (refused with a message later)
  bash workflow/openfoam/patch_interfoam.sh > /dev/null || \
    echo "wetbridge: patched interFoam not built; DNS cases with mesh_type bodyfitted will be refused" >&2
}

native() {
  [ -f src/liggghts/CMakeLists.txt ] || return 0
  cmake -S src/liggghts -B build -DCMAKE_BUILD_TYPE=Release > build.cmake.log 2>&1 || { cat build.cmake.log; exit 1; }
  cmake --build build -j 2 > build.make.log 2>&1 || { cat build.make.log; exit 1; }
  rm -f build.cmake.log build.make.log
}

for step in "$@"; do "$step"; done
