#!/usr/bin/env bash
# Creates (or refreshes) the Python virtual environment of the peer tools the tests use as
# judges: target/peers/venv, from tests/peers/requirements.txt. Prints the venv's python.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
venv="${IRISPATH_VENV:-$root/target/peers/venv}"
req="$root/tests/peers/requirements.txt"
stamp="$venv/.requirements"
if [ ! -x "$venv/bin/python" ] || ! cmp -s "$req" "$stamp"; then
  python3 -m venv "$venv" >&2
  "$venv/bin/python" -m pip install --quiet --disable-pip-version-check -r "$req" >&2
  cp "$req" "$stamp"
fi
echo "$venv/bin/python"
