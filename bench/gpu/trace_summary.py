#!/usr/bin/env python3
"""What a whole run's GPU time went into, from a kernel trace (bench/gpu/kernel_trace.cpp): per
kernel (its name cut at the first '<' or '('), the count, the total and mean duration [us] and
the share of the traced span; and how much of the span the GPU was busy at all (the rest is
the host: launches, synchronisations, the exchange).
usage: trace_summary.py TRACE.csv [--top N]
"""
import argparse
import csv
import re
import sys
from collections import defaultdict


GENERIC = {"void", "forall_kernel", "forall_lanes_kernel", "unsigned", "long", "int", "double", "float",
           "decltype", "operator", "lambda"}


def short(name: str) -> str:
    """The kernel's own name, or for the forall dispatchers the function whose loop body it runs
    (the first name in the template arguments that is followed by its own arguments)."""
    tokens = [t for t in re.findall(r"([A-Za-z_]\w*)\s*(?=[<(])", name) if t not in GENERIC]
    return tokens[0] if tokens else name[:45]


def main(argv):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("trace")
    parser.add_argument("--top", type=int, default=15)
    args = parser.parse_args(argv)
    spans = []
    total = defaultdict(float)
    count = defaultdict(int)
    with open(args.trace) as stream:
        for row in csv.DictReader(stream):
            start, end = int(row["start_ns"]), int(row["end_ns"])
            key = short(row["name"])
            total[key] += end - start
            count[key] += 1
            spans.append((start, end))
    if not spans:
        print("trace_summary: no kernels")
        return 1
    spans.sort()
    busy, current_start, current_end = 0, spans[0][0], spans[0][1]
    for start, end in spans[1:]:  # the union of the kernels' intervals
        if start > current_end:
            busy += current_end - current_start
            current_start, current_end = start, end
        else:
            current_end = max(current_end, end)
    busy += current_end - current_start
    span = spans[-1][1] - spans[0][0]
    print(f"trace: {len(spans):,} kernels over {span / 1e9:.3f} s; GPU busy {100 * busy / span:.1f}% of it")
    for key in sorted(total, key=total.get, reverse=True)[: args.top]:
        print(f"  {key:45s} {count[key]:9,d} x {total[key] / count[key] / 1e3:8.2f} us = {total[key] / 1e9:8.3f} s "
              f"({100 * total[key] / span:5.1f}%)")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
