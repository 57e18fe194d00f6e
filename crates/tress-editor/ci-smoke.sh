#!/usr/bin/env bash
# Smoke test of the editor under a virtual X server: `tress-editor --screenshot` on an example
# graph must write a non-empty PNG of the requested size. Installs nothing itself.
#
# Debian packages CI must install first (apt-get install -y ...):
#   xvfb xauth libgl1-mesa-dri libegl1 libxkbcommon-x11-0 libxcursor1 libxrandr2 libxi6
# (and, for the egui_kittest snapshot tests of `cargo test -p tress-editor`:
#   mesa-vulkan-drivers libvulkan1)
#
# Usage: crates/tress-editor/ci-smoke.sh [PATH/TO/tress-editor]   (run from the workspace root;
# without an argument it builds the release binary with cargo).
set -euo pipefail

root="$(cd "$(dirname "$0")/../.." && pwd)"
cd "$root"
bin="${1:-}"
if [[ -z "$bin" ]]; then
    cargo build --release -p tress-editor
    bin="${CARGO_TARGET_DIR:-$root/target}/release/tress-editor"
fi
graph="$root/graphs/brunette.json"
[[ -f "$graph" ]] || graph="$root/crates/tress-editor/tests/data/brunette.json"
out="$(mktemp -d)/editor-smoke.png"
export XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-$(mktemp -d)}"
chmod 700 "$XDG_RUNTIME_DIR"

for tool in xvfb-run xauth; do
    command -v "$tool" >/dev/null || { echo "ci-smoke: $tool is missing (install the packages listed at the top)" >&2; exit 1; }
done

timeout 180 xvfb-run -a -s "-screen 0 1280x800x24 -nolisten tcp" \
    "$bin" --screenshot "$out" --size 1200x760 "$graph"

[[ -s "$out" ]] || { echo "ci-smoke: no screenshot written" >&2; exit 1; }
# PNG signature, then the IHDR width and height (big-endian u32 at bytes 16..24).
sig="$(head -c 8 "$out" | od -An -tx1 | tr -d ' \n')"
[[ "$sig" == "89504e470d0a1a0a" ]] || { echo "ci-smoke: $out is not a PNG" >&2; exit 1; }
w=$((16#$(dd if="$out" bs=1 skip=16 count=4 2>/dev/null | od -An -tx1 | tr -d ' \n')))
h=$((16#$(dd if="$out" bs=1 skip=20 count=4 2>/dev/null | od -An -tx1 | tr -d ' \n')))
size=$(stat -c %s "$out")
if [[ "$w" != 1200 || "$h" != 760 ]]; then
    echo "ci-smoke: screenshot is ${w}x${h}, expected 1200x760" >&2
    exit 1
fi
if (( size < 20000 )); then
    echo "ci-smoke: screenshot is suspiciously small ($size bytes)" >&2
    exit 1
fi
echo "ci-smoke: editor screenshot ${w}x${h}, $size bytes: ok"
