#!/bin/bash
# ivory_solve's report.html in a real browser (headless Chromium): a tiny solve with a held-out
# photo, then the page as Chromium builds it after its scripts ran (--dump-dom). Every <img>
# must decode (the page's own script writes naturalWidth into data-natural-width and the count
# into <body data-images-decoded="K/N">), there must be one image per photo plus the
# convergence plot, one parameter row per free scalar of the solve's stdout table, and the held
# out photo marked so. As a control, the same page with one comparison PNG corrupted must show
# that image as not decoded. And a screenshot of the page lands at $2 (a PNG of the window's size).
# Usage: report_browser_test.sh BUILD_DIR SCREENSHOT.png. Exit 77 (skipped) without Chromium.
set -euo pipefail
build="$1"
screenshot="$2"
if ! command -v chromium > /dev/null; then
  echo "SKIP: chromium is not installed (scripts/install-deps.sh installs it)"
  exit 77
fi
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
fail() {
  echo "FAIL: $*" >&2
  exit 1
}
chrome() {
  timeout 60 chromium --headless=new --no-sandbox --disable-gpu --user-data-dir="$work/profile" \
    --allow-file-access-from-files --virtual-time-budget=5000 "$@" 2>> "$work/chromium.log"
}

"$build/data/ivory_synth" --out="$work/capture" --cameras=1 --lights=3 --width=24 --height=18 \
  --spp=4 --tooth_rings=16 --tooth_segments=16 --max_depth=8 > "$work/synth.log" 2>&1 ||
  { cat "$work/synth.log" >&2; fail "ivory_synth"; }
# Hold out the last photo (photos/CAMERA_LIGHT.exr; synthetic names have no '_').
held="$(basename "$(ls "$work/capture/photos"/*.exr | sort | tail -1)" .exr)"
"$build/solver/ivory_solve" --scene="$work/capture/scene.json" --out="$work/fit" \
  --optimizer=adam --iterations=2 --spp=1 --max_depth=4 --compare_spp=4 --progress=false \
  --holdout="${held%%_*}:${held#*_}" > "$work/solve.log" 2>&1 ||
  { cat "$work/solve.log" >&2; fail "ivory_solve"; }
grep -q "report.html" "$work/solve.log" || fail "the final 'wrote' line does not name report.html"
free="$(sed -n 's/^fit report: \([0-9]*\) of .*/\1/p' "$work/solve.log")"
photos="$(ls "$work/fit/compare"/*.png | wc -l)"
[ -n "$free" ] && [ "$free" -gt 0 ] || fail "no free parameter count in the solve's output"
[ "$photos" -eq 3 ] || fail "expected 3 comparison images, found $photos"
images=$((photos + 1))

# One load gives the DOM after the scripts ran and the screenshot.
rm -f "$screenshot"
chrome --dump-dom --screenshot="$screenshot" --window-size=1200,1600 \
  "file://$work/fit/report.html" > "$work/dom.html"
decoded="$(grep -o 'data-images-decoded="[0-9]*/[0-9]*"' "$work/dom.html" || true)"
[ "$decoded" = "data-images-decoded=\"$images/$images\"" ] ||
  fail "expected all $images images decoded, the page says '${decoded:-nothing}'"
widths="$(grep -o 'data-natural-width="[0-9]*"' "$work/dom.html" | grep -vc '"0"' || true)"
[ "$widths" -eq "$images" ] || fail "$widths of $images <img> have a naturalWidth > 0"
rows="$(grep -o '<tr class="param"' "$work/dom.html" | wc -l)"
[ "$rows" -eq "$free" ] || fail "$rows parameter rows, the solve has $free free parameters"
held_out="$(grep -o 'data-role="held-out"' "$work/dom.html" | wc -l)"
fitted="$(grep -o 'data-role="fitted"' "$work/dom.html" | wc -l)"
[ "$held_out" -eq 1 ] && [ "$fitted" -eq 2 ] ||
  fail "expected 2 fitted photos and 1 held out, the page marks $fitted and $held_out"

# Control: a corrupt PNG must count as not decoded, with a visible note.
cp -r "$work/fit" "$work/broken"
printf 'not a PNG' > "$work/broken/compare/$held.png"
chrome --dump-dom "file://$work/broken/report.html" > "$work/broken.html"
grep -q "data-images-decoded=\"$((images - 1))/$images\"" "$work/broken.html" ||
  fail "a corrupt PNG was not detected: $(grep -o 'data-images-decoded="[^"]*"' "$work/broken.html")"
grep -q 'class="broken"' "$work/broken.html" || fail "no note on the image that did not load"

[ -f "$screenshot" ] || fail "no screenshot at $screenshot"
signature="$(head -c 8 "$screenshot" | od -An -tx1 | tr -d ' \n')"
[ "$signature" = "89504e470d0a1a0a" ] || fail "$screenshot is not a PNG"
size_of() { od -An -tu1 -j "$1" -N 4 "$screenshot" | awk '{print $1*16777216+$2*65536+$3*256+$4}'; }
[ "$(size_of 16)" -eq 1200 ] && [ "$(size_of 20)" -eq 1600 ] ||
  fail "$screenshot is $(size_of 16)x$(size_of 20), not the 1200x1600 window"
bytes="$(stat -c %s "$screenshot")"
[ "$bytes" -gt 20000 ] || fail "$screenshot has only $bytes bytes: a blank page?"
echo "report.html: $images/$images images decoded, $rows parameter rows, 1 held-out photo;" \
  "screenshot $screenshot ($bytes bytes)"
