#!/usr/bin/env bash
# Loads the HTML page of a plan (examples/tumbling.toml) in headless Chromium:
# the page must show the step its URL asks for, advance when playing, and draw
# the object (its fill colour counted in a screenshot). Installs Debian's
# chromium where it is missing; prints SKIP and exits 0 where it cannot.
set -euo pipefail
cd "$(dirname "$0")/.."

find_browser() { command -v chromium || command -v chromium-browser || true; }
browser=$(find_browser)
if [ -z "$browser" ]; then
  echo "== Browser: installing Debian's chromium"
  if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null &&
    apt-get update -qq &&
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null; then
    browser=$(find_browser)
  fi
  if [ -z "$browser" ]; then
    echo "SKIP: browser test: chromium is missing and could not be installed with apt-get"
    exit 0
  fi
fi

echo "== Browser: the plan's HTML page in headless $("$browser" --version 2>/dev/null || echo chromium)"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cargo run -q -p gm-cli -- plan examples/tumbling.toml --quiet --out "$work/plan.json" >/dev/null
cargo run -q -p gm-cli -- render "$work/plan.json" --html "$work/page.html" >/dev/null
last=$(python3 -c 'import json, sys; print(json.load(open(sys.argv[1]))["summary"]["steps"])' "$work/plan.json")
url="file://$work/page.html"

chrome() {
  "$browser" --headless --no-sandbox --disable-gpu --hide-scrollbars --no-first-run \
    --user-data-dir="$work/profile" "$@" 2>>"$work/chromium.log"
}
fail() {
  echo "FAIL: browser test: $*"
  tail -n 20 "$work/chromium.log" 2>/dev/null || true
  exit 1
}

# The step in the URL: the script ran, the panel and the picture show step 5.
chrome --dump-dom "$url#step=5" >"$work/step.html" || fail "chromium could not load the page"
grep -q "id=\"step-index\">5 / $last<" "$work/step.html" || fail "the panel does not show step 5 of $last"
grep -q 'id="step-kind" class="kind-displace">displace<' "$work/step.html" || fail "the panel does not show the step's kind"
grep -q 'class="object"' "$work/step.html" || fail "the picture has no object"
fill=$(grep -o 'class="object" fill="#[0-9a-f]\{6\}"' "$work/step.html" | head -n 1 | grep -o '#[0-9a-f]\{6\}')
echo "ok: #step=5 shows step 5 / $last"

# Playing advances the step (virtual time runs the page's timer).
chrome --virtual-time-budget=3000 --dump-dom "$url#play" >"$work/play.html" || fail "chromium could not play the page"
played=$(grep -o 'id="step-index">[0-9]*' "$work/play.html" | grep -o '[0-9]*$')
[ "${played:-0}" -gt 0 ] || fail "playing did not advance the step"
echo "ok: #play advanced to step $played"

# A screenshot of step 5 shows the object: enough pixels of its fill colour.
chrome --window-size=1280,900 --screenshot="$work/step.png" "$url#step=5" >/dev/null ||
  fail "chromium took no screenshot"
python3 - "$work/step.png" "$fill" <<'PY' || fail "the screenshot does not show the object"
import struct, sys, zlib

path, fill = sys.argv[1], sys.argv[2]
want = tuple(int(fill[i:i + 2], 16) for i in (1, 3, 5))
data = open(path, "rb").read()
assert data[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG"
pos, idat = 8, b""
while pos < len(data):
    n, kind = struct.unpack(">I4s", data[pos:pos + 8])
    body = data[pos + 8:pos + 8 + n]
    if kind == b"IHDR":
        width, height, depth, colour, _, _, interlace = struct.unpack(">IIBBBBB", body)
    elif kind == b"IDAT":
        idat += body
    pos += 12 + n
assert depth == 8 and colour in (2, 6) and interlace == 0, "unexpected PNG format"
bpp = 3 if colour == 2 else 4
raw = zlib.decompress(idat)
stride = width * bpp
prev = bytearray(stride)
count = 0
for y in range(height):
    start = y * (stride + 1)
    kind, line = raw[start], bytearray(raw[start + 1:start + 1 + stride])
    for x in range(stride):
        a = line[x - bpp] if x >= bpp else 0
        b = prev[x]
        c = prev[x - bpp] if x >= bpp else 0
        if kind == 1:
            line[x] = (line[x] + a) & 255
        elif kind == 2:
            line[x] = (line[x] + b) & 255
        elif kind == 3:
            line[x] = (line[x] + (a + b) // 2) & 255
        elif kind == 4:
            p = a + b - c
            pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
            line[x] = (line[x] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
    for x in range(0, stride, bpp):
        if all(abs(line[x + i] - want[i]) <= 2 for i in range(3)):
            count += 1
    prev = line
print(f"ok: the screenshot ({width}x{height}) has {count} pixels of the object's fill {fill}")
sys.exit(0 if count > 2000 else 1)
PY
