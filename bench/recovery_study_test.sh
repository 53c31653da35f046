#!/bin/bash
# Runs `recovery_study --quick` and checks that RESULTS.md and the convergence plot exist and
# that RESULTS.md has every section, with the command line and numbers in its tables.
set -euo pipefail
study="$1"
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
"$study" --quick --out="$out/study" --threads=2
r="$out/study/RESULTS.md"
test -s "$r"
test -s "$out/study/convergence_literature.png"
for section in "# Recovery study" "## (a) Single incisor, literature start" \
    "### Parameter error vs truth" "### Image error at the final parameters" \
    "### Time per iteration and where it goes" "### Convergence" "## Fig. 9 ablation" \
    "## (b) 14-tooth jaw" "## Acceptance checks" "## Identifiability" \
    "Standard errors from the photos' noise" "What these photos determine" \
    "the identified ones within 10 %" "vs truth render"; do
  grep -qF -- "$section" "$r" || { echo "RESULTS.md lacks: $section"; exit 1; }
done
grep -qF -- "recovery_study --quick --out=$out/study" "$r"
for opt in adam gauss_newton lbfgs ncg; do
  grep -qE "^\| $opt \| [0-9]" "$r" || { echo "no table row for $opt"; exit 1; }
  test -s "$out/study/single/literature_$opt/fit.json"
done
grep -qE "^\| enamel\.sigma_t \| [0-9.]+ \| [0-9.]+ \|" "$r"
# The standard-error table has a row per free scalar, with a number or "not identified".
grep -qE "^\| teeth\[0\]\.dentin\.albedo\[0\] \| [0-9.]+ \| ([0-9.]+|not identified) \|" "$r"
# --evaluate re-renders a finished run with the study's seeds: at the study's eval_spp its row
# must be the study's own image-error row, figure for figure.
"$study" --evaluate="$out/study/single/literature_gauss_newton" --capture="$out/study/single/capture" \
    --fitted_lights=3 --out="$out/eval" --threads=2 > /dev/null
e="$out/eval/EVALUATION.md"
row="$(grep -F "| $out/study/single/literature_gauss_newton |" "$e" | head -1 | sed 's/^| [^|]* |//')"
test -n "$row" || { echo "EVALUATION.md has no row for the run"; exit 1; }
grep -qF -- "| gauss_newton |$row" "$r" || { echo "--evaluate differs from RESULTS.md: $row"; exit 1; }
# Its parameter table's dentin surface distance (start -> fit) is the study's for that run
# (RESULTS.md's distance row: start, then adam, gauss_newton, lbfgs, ncg).
params="$(grep -F "| $out/study/single/literature_gauss_newton |" "$e" | sed -n 2p)"
distance="$(echo "$params" | grep -oE '[0-9.]+ -> [0-9.]+ \([0-9.]+x\) \|$' | sed 's/ (.*//')"
start="${distance% -> *}" fit="${distance#* -> }"
test -n "$start" -a -n "$fit" || { echo "EVALUATION.md has no dentin surface distance: $params"; exit 1; }
grep -qE "^\| dentin surface distance, mm \(corresponding vertices\) \| $start \| [0-9.]+ \| $fit \|" "$r" ||
  { echo "--evaluate's dentin surface distance $start -> $fit is not RESULTS.md's"; exit 1; }
# A misspelt --optimizers is refused by name before any work.
if "$study" --quick --out="$out/bad" --optimizers=gauss_newton,gauss-newton 2> "$out/bad.err"; then
  echo "--optimizers=gauss-newton was accepted"; exit 1
fi
grep -qF 'unknown optimiser "gauss-newton"' "$out/bad.err"
test ! -e "$out/bad/RESULTS.md"
echo "recovery_study_test: ok"
