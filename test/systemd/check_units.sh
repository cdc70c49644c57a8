#!/usr/bin/env bash
# Checks the systemd units offline: `systemd-analyze verify` (syntax, executables, dependencies)
# and `systemd-analyze security --offline=true` (the exposure score; fails above the threshold).
#   check_units.sh CONFIGURED_UNIT_DIR SOURCE_UNIT_DIR CAHSORD_BINARY CONFIG_FILE MODE
# MODE: verify | security. The installed paths in cahsord.service are replaced by the build's
# binary and the source tree's profile, so verify can check that ExecStart exists.
set -euo pipefail
built=$1 src=$2 bin=$3 cfg=$4 mode=$5
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
sed -E "s#^ExecStart=[^ ]+ --config [^ ]+#ExecStart=$bin --config $cfg#" "$built/cahsord.service" \
  >"$work/cahsord.service"
cp "$src/cahsor-can0.service" "$src/cahsor-lcm-route.service" "$work/"
grep -q "^ExecStart=$bin --config $cfg" "$work/cahsord.service"
case $mode in
  verify)
    # The can0 device unit does not exist on a machine without that interface; verify reports
    # dependency problems on stderr and returns non-zero only for real errors in our files.
    out=$(systemd-analyze verify --man=no "$work/cahsord.service" "$work/cahsor-can0.service" \
      "$work/cahsor-lcm-route.service" 2>&1) || {
      echo "$out"
      exit 1
    }
    echo "$out"
    if echo "$out" | grep -v "sys-subsystem-net-devices-can0.device" | grep -qiE "unknown|invalid|failed|error"; then
      exit 1
    fi
    echo "verify: ok"
    ;;
  security)
    # Exposure: 0 (best) .. 10; fail above the threshold so hardening cannot silently regress.
    systemd-analyze security --offline=true --threshold=25 --no-pager "$work/cahsord.service" | tail -3
    ;;
esac
