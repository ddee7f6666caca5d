#!/usr/bin/env bash
# Run `freecadcmd -t TestPolarFill` with the checkout installed as an add-on in
# a throw-away HOME (so the user's FreeCAD settings and Mod folder are not
# touched).  Fails when freecadcmd exits non-zero, when its output reports a
# failure or error, or when it ran no test.  Usage: scripts/freecadcmd_tests.sh [freecadcmd]
set -uo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
fc=${1:-freecadcmd}
home=$(mktemp -d /tmp/polarfill-fchome.XXXXXX)
trap 'rm -rf "$home"' EXIT
mkdir -p "$home/.local/share/FreeCAD/Mod"
ln -s "$root" "$home/.local/share/FreeCAD/Mod/PolarFill"
log="$home/freecadcmd-tests.log"
env -u PYTHONPATH HOME="$home" XDG_RUNTIME_DIR="$home" "$fc" -t TestPolarFill 2>&1 | tee "$log"
rc=${PIPESTATUS[0]}
if [ "$rc" -ne 0 ]; then
    echo "freecadcmd -t TestPolarFill: exit code $rc" >&2
    exit 1
fi
if grep -Eq '^FAILED \(' "$log" || ! grep -Eq '^Ran [1-9][0-9]* tests? in' "$log" || ! grep -Eq '^OK' "$log"; then
    echo "freecadcmd -t TestPolarFill: failures, errors or no tests in its output" >&2
    exit 1
fi
