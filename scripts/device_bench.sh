#!/usr/bin/env bash
# The hardware-GPU check of issue 14, for a lent device machine (which reaches no package
# registry): build here, carry the binary, run this there.
#
#   cargo build --release --bin vitreous            # here
#   # then, with the device tool: carry ["target/release/vitreous"], timeout 540 s:
#   bash scripts/device_bench.sh
#
# It runs `vitreous bench --json` on every built-in scene at 1024 x 1024 on the machine's
# hardware adapter (the library ranks hardware first) and writes the JSON array, the adapter
# list and the log to $OUT (or ./device-out without one). The target: every scene's
# `speedup_vs_trace` at least 100 (the tracer runs on the machine's CPU cores).
set -euo pipefail
out="${OUT:-./device-out}"
mkdir -p "$out"
export XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-/tmp/xdg-$$}"
mkdir -p "$XDG_RUNTIME_DIR" && chmod 700 "$XDG_RUNTIME_DIR"
bin=./target/release/vitreous
if [ ! -x "$bin" ]; then
    echo "no $bin: build it here and carry it (the device machine reaches no registry)" >&2
    exit 2
fi
nvidia-smi > "$out/nvidia-smi.txt" 2>&1 || true
"$bin" --version > "$out/version.txt" 2>&1 || true
# Every scene at 1024 x 1024, FRAMES views of the orbit (default 8), 2 of them traced (1 spp for
# the tracer's time, 4 x 4 for FLIP); stderr (progress, the adapter line) to the log. On the CPU
# side a ball's view takes seconds (its tessellation's solves), so keep the views few within
# the lend's minutes.
"$bin" bench --width 1024 --height 1024 --frames "${FRAMES:-8}" --trace-frames 2 --json \
    > "$out/bench-1024.json" 2> "$out/bench-1024.log"
python3 - "$out/bench-1024.json" <<'PY' || true
import json, sys
for r in json.load(open(sys.argv[1])):
    print(f"{r['scene']:18} {r['adapter']}: frame {r['frame_ms_median']:.2f} ms, "
          f"view CPU {r['view_cpu_ms_median']:.1f} ms, tracer {r['trace_1spp_ms']:.0f} ms, "
          f"x{r['speedup_vs_trace']:.1f}, FLIP {r['flip_vs_trace']:.4f}")
PY
