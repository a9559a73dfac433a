#!/usr/bin/env bash
# Installs what wetbridge needs, idempotently; quick when everything is there.
#   workflow/install.sh system   Debian packages (through sudo when not root)
#   workflow/install.sh venv     .venv with the pinned Python dependencies + wetbridge (editable)
#   workflow/install.sh openfoam build/openfoam/bin/interFoam, the patched interFoam that body-fitted
#                                DNS meshes need (workflow/openfoam/patch_interfoam.sh); never fails the install
#   workflow/install.sh native   the LIGGGHTS extension (fix wet/bridge) in build/
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
cd "$here"

APT_PACKAGES="openfoam liggghts libliggghts-dev liggghts-doc libopenmpi-dev openmpi-bin python3-venv cmake g++ make binutils slurm-wlm munge slurmdbd mariadb-server"

system() {
  local missing=""
  for p in $APT_PACKAGES; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing="$missing $p"
  done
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
