#!/usr/bin/env bash
# The project's test command: installs the peer tools, then runs every test of the workspace.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
cd "$root"
IRISPATH_PYTHON="$(scripts/peers.sh)"
export IRISPATH_PYTHON
cargo test --workspace --locked "$@"
