#!/usr/bin/env bash
# Builds bench/cgal/vsa_driver against Debian's header-only CGAL 5.5:
#   apt-get install -y libcgal-dev libgmp-dev libmpfr-dev libboost-dev
# Usage: bench/cgal/build.sh   (writes bench/cgal/vsa_driver; about a minute)
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
"${CXX:-g++}" -std=c++17 -O3 -DNDEBUG -DCGAL_NDEBUG -march=native \
  -o "$here/vsa_driver" "$here/vsa_driver.cpp" -lgmp -lmpfr
