#!/usr/bin/env bash
# The GPU workstation check: one command that measures ibrod on a real GPU
# and writes everything into one directory (JSON, Markdown, logs, frames).
#
#   scripts/gpu-check.sh [--small] [--out DIR] [--bin PATH]
#
# Full mode (a hardware GPU; well under 8 minutes on one H100/H200):
#   1. `ibrod info`; fails if only a software adapter is found;
#   2. `ibrod bench` with both FFTs (ours also with --separate-passes) at 64³, 128³, 256³, 512³ (a size that
#      does not fit, or that an FFT does not support, is reported and the
#      other sizes are still measured);
#   3. `ibrod converge --rungs 32,64,128,256 --end 40 --at 10,20,30 --backend gpu`
#      (paper Tables 3/4; the m = 64 ratio, and each rung's motion at each
#      comparison time) with the f32 GPU against f64 CPU row on 32³;
#   4. the fig4 scene to t = 120 s on the GPU and on the CPU backend, onset
#      of buckling and final Tw, Wr, Lk side by side;
#   5. frames of the GPU fig4 run rendered on the GPU adapter.
# --small: the same pipeline at toy sizes on any adapter (lavapipe too), so
# CI proves everything that does not depend on the hardware.
#
# Outputs in DIR: info.txt, bench-<fft>.json/.md, converge/ (json, png,
# report), fig4-gpu/, fig4-cpu/ (runs), frames/, summary.json, summary.md,
# and one log per step in logs/. summary.md is the fragment for README's
# speed section and VALIDATION.md's convergence section (docs/gpu-check.md
# says how it is pasted).
#
# On a bare machine without the Vulkan loader, put its .deb files in .gl/
# (docs/gpu-check.md says how); they are unpacked first.
set -u
small=0
out=""
bin=""
while [ $# -gt 0 ]; do
  case "$1" in
    --small) small=1 ;;
    --out) out="$2"; shift ;;
    --bin) bin="$2"; shift ;;
    -h|--help) sed -n '2,30p' "$0"; exit 0 ;;
    *) echo "gpu-check: unknown argument '$1' (expected --small, --out DIR, --bin PATH)" >&2; exit 2 ;;
  esac
  shift
done
root=$(cd "$(dirname "$0")/.." && pwd)
out=${out:-gpu-check-$(date -u +%Y%m%dT%H%M%S)}
mkdir -p "$out/logs" || exit 2
out=$(cd "$out" && pwd)
export XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-$(mktemp -d)}"

# The Vulkan loader, when the machine lacks it and .gl/ carries it.
if ! ldconfig -p 2>/dev/null | grep -q libvulkan.so.1 && ls "$root"/.gl/*.deb >/dev/null 2>&1; then
  for f in "$root"/.gl/*.deb; do dpkg -x "$f" /; done
  ldconfig
fi
if [ -z "${VK_DRIVER_FILES:-}" ] && [ -f /usr/local/nvidia/share/vulkan/icd.d/nvidia_icd.json ]; then
  export VK_DRIVER_FILES=/usr/local/nvidia/share/vulkan/icd.d/nvidia_icd.json
fi

if [ -z "$bin" ]; then
  bin="$root/target/release/ibrod"
  if [ ! -x "$bin" ]; then
    echo "gpu-check: building the release binary" >&2
    (cd "$root" && cargo build --release --locked) || { echo "gpu-check: build failed" >&2; exit 2; }
  fi
fi
[ -x "$bin" ] || { echo "gpu-check: $bin is not an executable ibrod" >&2; exit 2; }

failed=()
# step NAME CMD...: run, log to logs/NAME.log, record a failure and go on.
step() {
  local name=$1; shift
  local t0=$SECONDS
  echo "== $name: $*" >&2
  if "$@" >"$out/logs/$name.log" 2>&1; then
    echo "   ok ($((SECONDS - t0)) s)" >&2
    return 0
  fi
  echo "   FAILED ($((SECONDS - t0)) s): see $out/logs/$name.log" >&2
  tail -n 5 "$out/logs/$name.log" >&2
  failed+=("$name")
  return 1
}

if [ $small = 1 ]; then
  sizes="16 32"; bench_steps=5
  rungs=16,32; conv_end=0.2; conv_extra=(--delta-width 0.3125 --at 0.1)
  fig_scene=quick; fig_end=0.5; fig_every=(); frame_size=320x160
else
  sizes="64 128 256 512"; bench_steps=20
  rungs=32,64,128,256; conv_end=40; conv_extra=(--at 10,20,30)
  fig_scene=fig4; fig_end=120; frame_size=1280x640
fi

# 1. The adapter.
"$bin" info >"$out/info.txt" 2>&1
first=$(grep -m1 -A0 '^        ' "$out/info.txt" | sed 's/^ *//')
if [ -z "$first" ]; then
  echo "gpu-check: no GPU adapter found:" >&2; cat "$out/info.txt" >&2; exit 1
fi
case "$first" in
  *software*)
    if [ $small = 0 ]; then
      echo "gpu-check: only a software adapter was found ($first); this check measures hardware. Use --small to test the pipeline." >&2
      exit 1
    fi ;;
esac
echo "gpu-check: adapter $first" >&2

# 2. Speed, both FFTs, and ours with every pass a separate dispatch (what
# fusing passes across the FFT saves on this card); a size that does not fit
# is reported in the table.
for variant in stockham stockham-separate vkfft; do
  case $variant in
    stockham-separate) args=(--fft stockham --separate-passes) ;;
    *) args=(--fft "$variant") ;;
  esac
  step "bench-$variant" "$bin" bench --backend gpu "${args[@]}" --cells "${sizes// /,}" --steps "$bench_steps" \
    --json "$out/bench-$variant.json" --markdown "$out/bench-$variant.md"
done

# 3. Convergence (Tables 3 and 4), with the f32 against f64 row.
step converge "$bin" converge --rungs "$rungs" --end "$conv_end" --backend gpu "${conv_extra[@]}" --out "$out/converge" \
  && cp "$out/logs/converge.log" "$out/converge/report.txt"

# 4. The buckling run on both backends; 5. frames on the GPU adapter.
step fig-gpu "$bin" run "$fig_scene" --backend gpu --fft stockham --end "$fig_end" --out "$out/fig-gpu" --force
step fig-cpu "$bin" run "$fig_scene" --backend cpu --end "$fig_end" --out "$out/fig-cpu" --force
step frames "$bin" render "$out/fig-gpu" --size "$frame_size" --out "$out/frames"

# Onset (first time |Wr| > 0.5) and the last row, from a diagnostics.csv.
shape() {
  awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) c[$i] = i; next }
    { w = $c["writhe"]; if (w < 0) w = -w; if (onset == "" && w > 0.5) onset = $c["time"];
      t = $c["time"]; tw = $c["twist"]; wr = $c["writhe"]; lk = $c["link"] }
    END { if (onset == "") onset = "null";
      printf "{\"onset_s\": %s, \"time\": %s, \"twist\": %s, \"writhe\": %s, \"link\": %s}", onset, t, tw, wr, lk }' "$1"
}
fig_json() { [ -f "$1/diagnostics.csv" ] && shape "$1/diagnostics.csv" || printf null; }

frames=$(ls "$out/frames" 2>/dev/null | grep -c '\.png$')
{
  printf '{\n  "small": %s,\n  "adapter": "%s",\n  "machine": "%s",\n' \
    "$([ $small = 1 ] && echo true || echo false)" "${first//\"/\'}" "$(uname -srm)"
  printf '  "bench": ['
  sep=""
  for f in "$out"/bench-*.json; do [ -f "$f" ] && { printf '%s"%s"' "$sep" "$(basename "$f")"; sep=", "; }; done
  printf '],\n  "converge": %s,\n' "$([ -f "$out/converge/converge.json" ] && echo '"converge/converge.json"' || echo null)"
  printf '  "fig_scene": "%s",\n  "fig_gpu": %s,\n  "fig_cpu": %s,\n  "frames": %s,\n' \
    "$fig_scene" "$(fig_json "$out/fig-gpu")" "$(fig_json "$out/fig-cpu")" "$frames"
  printf '  "failed": ['
  sep=""; for f in "${failed[@]+"${failed[@]}"}"; do printf '%s"%s"' "$sep" "$f"; sep=", "; done
  printf ']\n}\n'
} >"$out/summary.json"

{
  echo "### GPU check on $first"
  echo
  echo "\`scripts/gpu-check.sh$([ $small = 1 ] && echo ' --small')\` on $(uname -srm), $(date -u +%Y-%m-%d)."
  echo
  for f in "$out"/bench-*.md; do [ -f "$f" ] && { cat "$f"; echo; }; done
  if [ -f "$out/converge/report.txt" ]; then
    echo "Convergence (\`ibrod converge --rungs $rungs --end $conv_end --backend gpu\`):"
    echo; echo '```'; grep -v '^step ' "$out/converge/report.txt"; echo '```'; echo
  fi
  echo "\`$fig_scene\` to t = $fig_end s (onset: first |Wr| > 0.5):"
  echo
  echo "| backend | onset, s | t, s | Tw | Wr | Lk |"
  echo "|---|---:|---:|---:|---:|---:|"
  for b in gpu cpu; do
    d="$out/fig-$b/diagnostics.csv"
    [ -f "$d" ] && awk -F, -v b="$b" 'NR == 1 { for (i = 1; i <= NF; i++) c[$i] = i; next }
      { w = $c["writhe"]; if (w < 0) w = -w; if (onset == "" && w > 0.5) onset = $c["time"];
        t = $c["time"]; tw = $c["twist"]; wr = $c["writhe"]; lk = $c["link"] }
      END { if (onset == "") onset = "—"; printf "| %s | %s | %s | %.3f | %.3f | %.3f |\n", b, onset, t, tw, wr, lk }' "$d"
  done
  echo
  echo "Frames rendered on the adapter: $frames."
  [ ${#failed[@]} -gt 0 ] && { echo; echo "Failed steps: ${failed[*]} (logs in logs/)."; }
} >"$out/summary.md"

echo "gpu-check: wrote $out/summary.json and $out/summary.md" >&2
if [ ${#failed[@]} -gt 0 ]; then
  echo "gpu-check: ${#failed[@]} step(s) failed: ${failed[*]}" >&2
  exit 1
fi
