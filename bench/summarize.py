#!/usr/bin/env python3
"""Markdown tables from `dtof_bench_kernels --benchmark_format=json` output.

    dtof_bench_kernels --benchmark_repetitions=5 --benchmark_format=json > run.json
    python3 bench/summarize.py run.json          # Mpixel/s per variant, and the ratios
    python3 bench/summarize.py --full run.json   # every benchmark: time, Mpixel/s, GB/s

Of the repetitions of each benchmark the fastest (least CPU time) is kept: on
a shared machine the slower ones measure the neighbours, not the kernel.
"""
import json
import sys
from collections import defaultdict


def load(path):
    with open(path) as f:
        doc = json.load(f)
    best = {}
    for b in doc["benchmarks"]:
        if b.get("run_type", "iteration") != "iteration":
            continue
        name = b.get("run_name", b["name"])
        if name not in best or b["cpu_time"] < best[name]["cpu_time"]:
            best[name] = b
    return doc.get("context", {}), best


def split(name):
    # corrected4/f32/640x480/dispatched/avx512bw  or  .../reference
    parts = name.split("/")
    kernel, sample, size, variant = parts[:4]
    isa = parts[4] if len(parts) > 4 else "scalar"
    return kernel, sample, size, variant, isa


def main(path, full=False):
    context, best = load(path)
    best_isa = context.get("dtof.best_isa", "")
    rows = defaultdict(dict)  # (kernel, sample, size) -> {(variant, isa): bench}
    for name, b in best.items():
        k, s, size, variant, isa = split(name)
        rows[(k, s, size)][(variant, isa)] = b

    def us(b):
        scale = {"ns": 1e-3, "us": 1.0, "ms": 1e3, "s": 1e6}[b["time_unit"]]
        return b["cpu_time"] * scale

    print(f"Machine: {context.get('host_name', '?')}, {context.get('num_cpus', '?')} CPUs at "
          f"{context.get('mhz_per_cpu', '?')} MHz, best instruction set {best_isa}; "
          f"library build {context.get('library_build_type', '?')}.\n")
    isas = sorted({isa for r in rows.values() for (v, isa) in r if v == "dispatched"},
                  key=lambda i: ["sse2", "sse4_2", "avx2", "avx512bw", "native"].index(i))
    if full:
        print("| kernel | input | frame | variant | time [us] | Mpixel/s | GB/s |")
        print("| --- | --- | --- | --- | ---: | ---: | ---: |")
        order = {"reference": 0, "dispatched": 1, "folded": 2, "roof": 3}
        for key in sorted(rows, key=lambda k: (k[0], k[1], int(k[2].split("x")[0]))):
            for (variant, isa), b in sorted(rows[key].items(), key=lambda kv: (order[kv[0][0]], kv[0][1])):
                print(f"| {key[0]} | {key[1]} | {key[2]} | {variant} {isa} | {us(b):.1f} | "
                      f"{b['pixels/s'] / 1e6:.1f} | {b['bytes/s'] / 1e9:.2f} |")
        print()
    # One row per kernel, input and frame: Mpixel/s of every variant, GB/s of the best and the roof.
    head = ["scalar"] + isas + [f"folded {best_isa}", f"roof {best_isa}"]
    print("| kernel | input | frame | " + " | ".join(head) + f" | GB/s {best_isa} | GB/s roof |")
    print("| --- | --- | --- |" + " ---: |" * (len(head) + 2))
    for key in sorted(rows, key=lambda k: (k[0], k[1], int(k[2].split("x")[0]))):
        r = rows[key]
        cells = [r.get(("reference", "scalar"))] + [r.get(("dispatched", i)) for i in isas] + \
                [r.get(("folded", best_isa)), r.get(("roof", best_isa))]
        mpx = [f"{c['pixels/s'] / 1e6:.0f}" if c else "-" for c in cells]
        best, roof = r.get(("dispatched", best_isa)), r.get(("roof", best_isa))
        gbs = [f"{c['bytes/s'] / 1e9:.1f}" if c else "-" for c in (best, roof)]
        print(f"| {key[0]} | {key[1]} | {key[2]} | " + " | ".join(mpx + gbs) + " |")

    print("\n| kernel | input | dispatched / scalar at 640x480 | dispatched / roof bytes/s at 1024x1024 "
          "| folded / run-time plan at 640x480 |")
    print("| --- | --- | ---: | ---: | ---: |")
    for k in sorted({key[0] for key in rows}):
        for s in sorted({key[1] for key in rows}):
            mid, big = rows.get((k, s, "640x480"), {}), rows.get((k, s, "1024x1024"), {})
            d_mid, ref = mid.get(("dispatched", best_isa)), mid.get(("reference", "scalar"))
            f_mid = mid.get(("folded", best_isa))
            d_big, roof = big.get(("dispatched", best_isa)), big.get(("roof", best_isa))
            speedup = f"{ref['cpu_time'] / d_mid['cpu_time']:.1f}x" if d_mid and ref else "-"
            of_roof = f"{100 * d_big['bytes/s'] / roof['bytes/s']:.0f} %" if d_big and roof else "-"
            fold = f"{d_mid['cpu_time'] / f_mid['cpu_time']:.2f}" if d_mid and f_mid else "-"
            print(f"| {k} | {s} | {speedup} | {of_roof} | {fold} |")


if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if a != "--full"]
    main(args[0] if args else "/dev/stdin", full="--full" in sys.argv)
