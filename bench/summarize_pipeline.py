#!/usr/bin/env python3
"""Markdown tables from `dtof_bench_pipeline --benchmark_format=json` output.

    dtof_bench_pipeline --benchmark_repetitions=5 --benchmark_format=json > run.json
    python3 bench/summarize_pipeline.py run.json            # ms per frame, 1 and n threads
    python3 bench/summarize_pipeline.py --stages run.json   # and the stage breakdown
    python3 bench/summarize_pipeline.py --compare before.json after.json

Of the repetitions of each benchmark the fastest (least wall-clock time) is
kept: on a shared machine the slower ones measure the neighbours.
"""
import json
import sys
from collections import defaultdict

STAGES = ["demultiplex_ms", "noise_ms", "align_ms", "estimate_ms", "denoise_ms", "total_ms"]
SIZES = ["160x120", "640x480", "1024x1024"]


def to_ms(b):
    return b["real_time"] * {"ns": 1e-6, "us": 1e-3, "ms": 1.0, "s": 1e3}[b["time_unit"]]


def load(path):
    with open(path) as f:
        doc = json.load(f)
    best = {}
    for b in doc["benchmarks"]:
        if b.get("run_type", "iteration") != "iteration":
            continue
        # without the "/min_time:..." and "/real_time" parts the options add
        name = "/".join(p for p in b.get("run_name", b["name"]).split("/")
                        if not p.startswith("min_time:") and p != "real_time")
        if name not in best or to_ms(b) < to_ms(best[name]):
            best[name] = b
    return doc.get("context", {}), best


def table(best):
    """(path, size) -> {threads: bench} for reconstruct/<path>/<size>/threads:<n>."""
    rows = defaultdict(dict)
    io = {}
    for name, b in best.items():
        parts = name.split("/")
        if parts[0] == "reconstruct" and len(parts) == 4:
            rows[(parts[1], parts[2])][int(parts[3].split(":")[1])] = b
        elif parts[0] == "io":
            io[(parts[1], parts[2])] = b
    return rows, io


def order(keys):
    return sorted(keys, key=lambda k: (k[0], SIZES.index(k[1]) if k[1] in SIZES else 99))


def fmt(v):
    return "" if v is None else (f"{v:.1f}" if v >= 10 else f"{v:.2f}")


def main(argv):
    stages = "--stages" in argv
    compare = "--compare" in argv
    files = [a for a in argv if not a.startswith("--")]
    if not files or (compare and len(files) != 2):
        print(__doc__)
        return 2
    context, best = load(files[-1])
    print(f"Machine: {context.get('host_name', '?')}, {context.get('num_cpus', '?')} CPUs at "
          f"{context.get('mhz_per_cpu', '?')} MHz, load average "
          f"{', '.join(f'{x:.1f}' for x in context.get('load_avg', []))}; "
          "fastest of the repetitions.\n")
    rows, io = table(best)
    threads = sorted({t for r in rows.values() for t in r})
    many = threads[-1] if threads else 1
    if compare:
        _, before = load(files[0])
        old, _ = table(before)
        print("| path | frame | " + " | ".join(
            f"before ms {t} thr | after ms {t} thr | gain" for t in threads) + " |")
        print("| --- | --- | " + " | ".join("---: | ---: | ---:" for _ in threads) + " |")
        for key in order(rows):
            cells = []
            for t in threads:
                a = rows[key].get(t)
                b = old.get(key, {}).get(t)
                am = to_ms(a) if a else None
                bm = to_ms(b) if b else None
                gain = f"{bm / am:.1f}x" if am and bm else ""
                cells += [fmt(bm), fmt(am), gain]
            print(f"| {key[0]} | {key[1]} | " + " | ".join(cells) + " |")
        return 0
    print("| path | frame | estimator | " + " | ".join(f"ms {t} thr" for t in threads) +
          f" | 1 / {many} thr | Mpixel/s 1 thr |")
    print("| --- | --- | --- | " + " | ".join("---:" for _ in threads) + " | ---: | ---: |")
    for key in order(rows):
        r = rows[key]
        one = r.get(1)
        label = (one or next(iter(r.values()))).get("label", "")
        cells = [fmt(to_ms(r[t])) if t in r else "" for t in threads]
        ratio = f"{to_ms(r[1]) / to_ms(r[many]):.2f}x" if 1 in r and many in r else ""
        rate = f"{one['pixels/s'] / 1e6:.1f}" if one and "pixels/s" in one else ""
        print(f"| {key[0]} | {key[1]} | {label} | " + " | ".join(cells) + f" | {ratio} | {rate} |")
    if stages:
        print("\nStages, ms per frame (reconstruction::seconds):\n")
        print("| path | frame | threads | " + " | ".join(s[:-3] for s in STAGES) + " |")
        print("| --- | --- | ---: | " + " | ".join("---:" for _ in STAGES) + " |")
        for key in order(rows):
            for t in threads:
                b = rows[key].get(t)
                if b:
                    print(f"| {key[0]} | {key[1]} | {t} | " +
                          " | ".join(fmt(b.get(s, 0.0)) for s in STAGES) + " |")
    if io:
        print("\n| folder | frame | ms | MB/s of input planes |")
        print("| --- | --- | ---: | ---: |")
        for key in order(io):
            b = io[key]
            mbs = f"{b['bytes/s'] / 1e6:.0f}" if "bytes/s" in b else ""
            print(f"| {key[0]} | {key[1]} | {fmt(to_ms(b))} | {mbs} |")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
