#!/usr/bin/env bash
# The SDK fixtures against an installed strata (.ci/run): with the four broken libraries beside
# the installed plugins, `strata plugins`, `validate`, `describe`, `graph` and a run of a pipeline
# that does not use them succeed and name each refused library; a run that uses one exits 2
# naming it; nothing is killed by a signal.
#   tests/sdk_fixtures/check_installed.sh PREFIX FIXTURE_PLUGIN_DIR CARMEN_LOG
set -uo pipefail
prefix="$1"
fixtures="$2"
carmen_log="$3"
strata="$prefix/bin/strata"
work="$(mktemp -d)"
export STRATA_PLUGIN_PATH="$fixtures"
failures=0
check() {  # check WHAT EXPECTED_EXIT CMD... : runs CMD, output in $work/out, $work/err
  local what="$1" want="$2"
  shift 2
  "$@" > "$work/out" 2> "$work/err"
  local rc=$?
  if [ "$rc" -ge 128 ]; then
    echo "FAIL $what: killed by signal $((rc - 128))"; cat "$work/err"; failures=$((failures + 1))
  elif [ "$rc" -ne "$want" ]; then
    echo "FAIL $what: exit $rc, expected $want"; cat "$work/err"; failures=$((failures + 1))
  else
    echo "ok   $what (exit $rc)"
  fi
}
expect_in() {  # expect_in FILE TEXT
  if ! grep -qF -- "$2" "$work/$1"; then
    echo "FAIL: '$2' not in $1:"; cat "$work/$1"; failures=$((failures + 1))
  fi
}

check "strata plugins" 0 "$strata" plugins
expect_in out "refused $fixtures/fixture_string_abi.so: built with C++ string ABI 0"
expect_in out "refused $fixtures/fixture_other_abi.so: built for plugin ABI 2"
expect_in out "refused $fixtures/fixture_bad_schema.so: stage type \"fixture.bad_schema\" has an unusable params schema"
expect_in out "fixture.abort_on_load"
expect_in out "map.grid2d"
check "strata plugins describe map.grid2d" 0 "$strata" plugins describe map.grid2d
check "strata plugins describe fixture.abort_on_load" 0 "$strata" plugins describe fixture.abort_on_load
pipelines="$prefix/share/strata/pipelines"
check "strata validate paper_2p5d.yaml" 0 "$strata" validate "$pipelines/paper_2p5d.yaml"
expect_in err "$fixtures/fixture_string_abi.so"
check "strata graph paper_3d.yaml" 0 "$strata" graph "$pipelines/paper_3d.yaml"

# A run that uses none of them: odometry of a CARMEN log to TUM.
for type in fixture.string_abi fixture.other_abi fixture.bad_schema fixture.abort_on_load; do
  printf 'pipeline: uses\nstages:\n  - id: f\n    type: %s\n' "$type" > "$work/$type.yaml"
done
check "strata run carmen_odometry.yaml (no fixture used)" 0 "$strata" run \
  "$pipelines/carmen_odometry.yaml" --out "$work/run" -q --set "log.path=$carmen_log" \
  --set log.laser=auto --set log.odom_from_laser=false
if [ ! -s "$work/run/odometry.tum" ]; then echo "FAIL: the run wrote no odometry.tum"; failures=$((failures + 1)); fi
for pair in fixture.string_abi:fixture_string_abi fixture.other_abi:fixture_other_abi \
            fixture.bad_schema:fixture_bad_schema fixture.abort_on_load:fixture_abort_on_load; do
  type="${pair%%:*}"; lib="${pair##*:}"
  check "strata run of a pipeline using $type" 2 "$strata" run "$work/$type.yaml" -q
  expect_in err "$fixtures/$lib.so"
done
rm -rf "$work"
echo "sdk fixtures: $failures failure(s)"
exit $((failures > 0))
