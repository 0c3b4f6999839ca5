#!/usr/bin/env bash
# Runs a fixed set of hexcal commands on the repository's own data and keeps what each printed
# and wrote, so a refactor can be checked to change nothing: run it with the binary from before
# and after, then `diff -r BEFORE AFTER`. Timings and the output directory's path are masked;
# everything else must match byte for byte.
#
#   scripts/reference-outputs.sh target/debug/hexcal /tmp/ref-before
#
# Run from the repository's root.
set -uo pipefail

given="$(realpath "${1:?usage: reference-outputs.sh HEXCAL_BINARY OUT_DIR}")"
out="${2:?usage: reference-outputs.sh HEXCAL_BINARY OUT_DIR}"
rm -rf "$out"
mkdir -p "$out"
out="$(realpath "$out")"
# Usage lines name the binary as it was started: always `hexcal`, whatever the file's name.
bindir="$(mktemp -d)"
trap 'rm -rf "$bindir"' EXIT
ln -s "$given" "$bindir/hexcal"
bin="$bindir/hexcal"

robot=assets/robots/sspm.toml
demo=assets/datasets/sspm-demo
jb=assets/datasets/jugglebot
tracker=assets/datasets/tracker-demo

# One command: NAME, then the arguments. OUT in an argument is the command's own folder.
run() {
  local name="$1"
  shift
  local dir="$out/$name"
  mkdir -p "$dir"
  local args=()
  for a in "$@"; do args+=("${a//OUT/$dir}"); done
  "$bin" "${args[@]}" >"$dir/stdout" 2>"$dir/stderr"
  echo "$?" >"$dir/exit"
}

run help --help
for sub in identify report plan simulate ik fk clearance repeatability accuracy features \
  frames table compensate deploy import measure; do
  run "help-$sub" "$sub" --help
done

run identify identify --robot $robot --measurements $demo/measurements.csv \
  --validate $demo/validation.csv --json OUT/run.json --out-robot OUT/cal.toml
run identify-ik identify --robot $robot --measurements $demo/measurements.csv --method ik-residual
run identify-cv identify --robot $robot --measurements assets/datasets/sspm-40/measurements.csv \
  --cross-validate 5
run identify-robust identify --robot $robot --measurements $demo/measurements.csv --robust
run identify-auto identify --robot $robot --measurements $demo/measurements.csv --model auto
run identify-tracker identify --robot $robot --measurements $tracker/measurements.csv \
  --validate $tracker/validation.csv --model joints,scale,quadratic,base-frame,tool --robust \
  --cmm-noise 0.002 --cross-validate 4
run identify-jb identify --robot $jb/robot.toml --measurements $jb/measurements.csv
run identify-jb-quad identify --robot $jb/robot.toml --measurements $jb/measurements.csv \
  --model joints,scale,quadratic --cmm-noise 0.3
run identify-wrong-robot identify --robot $robot --measurements $jb/measurements.csv
run report report --robot $robot --measurements $demo/measurements.csv \
  --validate $demo/validation.csv --out OUT/report.html
run report-jb report --robot $jb/robot.toml --measurements $jb/measurements.csv \
  --out OUT/report.html
run simulate simulate --robot $robot --poses 5 --validation-poses 3 --seed 7 --out-dir OUT/sim
run simulate-features simulate --robot $robot --features --poses 4 --seed 3 --out-dir OUT/sim
run simulate-features-inch simulate --robot $robot --features --inch --poses 3 --seed 3 \
  --out-dir OUT/sim
run simulate-tracker simulate --robot $robot --tracker --poses 4 --seed 2 --out-dir OUT/sim
run plan plan --robot $robot --poses 8 --seed 2 --out OUT/targets.csv
run plan-box plan --robot $robot --poses 8 --seed 2 --box 15,12,6,8 --out OUT/targets.csv
run plan-noise plan --robot $robot --poses 8 --seed 2 --noise 0.002 --out OUT/targets.csv
run plan-few plan --robot $robot --poses 6 --seed 2 --out OUT/targets.csv
run plan-tracker plan --robot $robot --poses 10 --seed 2 --instrument frames --sessions 2 \
  --tool 1,2,30 --out OUT/targets.csv
run plan-model plan --robot $robot --poses 8 --seed 2 --model joints,scale --out OUT/targets.csv
run fk fk --robot $robot --legs $demo/measurements.csv --out OUT/poses.csv
poses="$out/fk/poses.csv"
run ik ik --robot $robot --targets "$poses" --out OUT/legs.csv
run ik-pivot ik --robot $robot --targets "$poses" --pivot 0,0,20 --out OUT/legs.csv
run ik-no-gamma ik --robot $robot --targets $demo/measurements.csv --out OUT/legs.csv
run clearance clearance --robot $robot
run clearance-json clearance --robot $robot --json OUT/c.json
run repeatability repeatability --points $demo/repeatability.csv --json OUT/r.json
run accuracy accuracy --measurements $demo/validation.csv --json OUT/a.json
cal="$out/identify/cal.toml"
run table table --nominal $robot --calibrated "$cal" --out OUT/table.csv
run table-poses table --nominal $robot --calibrated "$cal" --poses --x -5:5:5 --out OUT/table.csv
run compensate compensate --robot "$cal" --targets "$poses" --out OUT/legs.csv
run compensate-poses compensate --robot "$cal" --targets "$poses" --poses --out OUT/legs.csv
run features-qif features tests/fixtures/cmm/qif-community-pts-sample.qif
run features-dms features tests/fixtures/cmm/nist-ipp-simple-output.dms
run deploy deploy linuxcnc --robot "$cal" --out OUT/deploy
run deploy-no-home deploy linuxcnc --robot $demo/truth.toml --out OUT/deploy
run deploy-inch deploy linuxcnc --robot "$cal" --units inch --out OUT/deploy
run import-back import linuxcnc --ini "$(ls "$out"/deploy/deploy/*.ini | head -1)" --out OUT/robot.toml
run simulate-bad-tool-value simulate --robot $robot --tool 1,x,3 --out-dir OUT/sim
run clearance-mc clearance --robot $robot --monte-carlo 200
run repeatability-bad repeatability --points $demo/measurements.csv
run frames-no-plan frames --features tests/fixtures/cmm/qif-community-pts-sample.qif --out OUT/m.csv
run simulate-serve-conflict simulate --robot $robot --serve-ippdme 0 --tracker --out-dir OUT/sim
run simulate-bad-tool simulate --robot $robot --tool 1,2 --out-dir OUT/sim
run plan-bad-tool plan --robot $robot --poses 8 --tool 1,2,3,4,5,6 --out OUT/t.csv
run plan-bad-box plan --robot $robot --poses 8 --box 1,2 --out OUT/t.csv
run plan-bad-instrument plan --robot $robot --instrument foo --out OUT/t.csv
run clearance-bad-band clearance --robot $robot --joint-clearance 5:1
run bad-robot identify --robot $demo/measurements.csv --measurements $demo/measurements.csv
run bad-measurements identify --robot $robot --measurements $robot
run bad-flag plan --robot $robot --poses x
run missing-file identify --robot /nonexistent.toml --measurements $demo/measurements.csv

# Mask what changes from run to run or with the output's place.
find "$out" -type f -print0 | xargs -0 sed -i -E \
  -e "s#$out#OUT#g" \
  -e 's/[0-9]+(\.[0-9]+)? ?(ms|s)\b/T/g'
echo "reference outputs in $out"
