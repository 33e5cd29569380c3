#!/usr/bin/env bash
# The project's test command: installs the peer tools, then runs every test of the workspace.
# On a fresh machine the peer venv is installed while the tests compile (pip waits on the
# network, the compiler on the cores).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
cd "$root"
logs="$(mktemp -d)"
trap 'rm -rf "$logs"' EXIT
scripts/peers.sh >"$logs/python" 2>"$logs/pip" &
peers=$!
if [ $# -eq 0 ]; then
  cargo test --workspace --locked --no-run
fi
if ! wait "$peers"; then
  cat "$logs/pip" >&2
  echo "scripts/peers.sh failed: the peer tools are not installed" >&2
  exit 1
fi
cat "$logs/pip" >&2
IRISPATH_PYTHON="$(cat "$logs/python")"
export IRISPATH_PYTHON
cargo test --workspace --locked "$@"
