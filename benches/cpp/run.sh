#!/usr/bin/env bash
# Builds and runs the Pinocchio side of the soft_capture_2joint comparison (not part of CI).
# Needs: pip install pin (Pinocchio 4.1 with its cmeel prefix) and Eigen 3.4 headers
# (apt-get install libeigen3-dev). Then compare with: cargo bench --bench eval -- soft_capture_2joint/qdd
set -euo pipefail
cd "$(dirname "$0")"
prefix=$(python3 -c 'import cmeel, os; print(os.path.join(os.path.dirname(cmeel.__file__), "..", "cmeel.prefix"))' 2>/dev/null || true)
[ -d "$prefix" ] || prefix=$(python3 -c 'import site; print(site.getsitepackages()[0])')/cmeel.prefix
out=${TMPDIR:-/tmp}/pinocchio_aba
g++ -O3 -DNDEBUG -std=c++17 -DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS -DBOOST_MPL_LIMIT_LIST_SIZE=30 -DBOOST_MPL_LIMIT_VECTOR_SIZE=30 pinocchio_aba.cpp -I"$prefix/include" -I/usr/include/eigen3 \
  -L"$prefix/lib" -Wl,-rpath,"$prefix/lib" -lpinocchio_default -lboost_serialization -lboost_filesystem -o "$out"
"$out"
