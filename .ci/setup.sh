# Sourced by .ci/run and .ci/main-job: installs the Debian packages, configures and builds.
# Usage: source .ci/setup.sh [extra cmake arguments]
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
if [ "$(id -u)" -eq 0 ]; then
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -q
  apt-get install -y -q --no-install-recommends $(grep -v '^#' .ci/packages)
else
  echo "not root: assuming the packages in .ci/packages are installed" >&2
fi
BUILD_DIR=${BUILD_DIR:-build}
cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Release "$@"
cmake --build "$BUILD_DIR" -j "$(nproc)"
