#!/usr/bin/env python3
"""Where an SPH step's GPU time goes, from a kernel trace (bench/gpu/kernel_trace.cpp).

Splits the trace into steps at each position loop (loop A), gathers the steps of each kind into
a phase (a plain run of SPH steps; the contact as a pass of its own, inside loop A, beside loop
B alone or with the listed particles' update; the plain steps between the blocks of a contact
that bench_sph_contact interleaves with the contact off), and prints per phase the median of
each kernel's duration and of the gaps between them, in microseconds (GPU clock). Steps with
other kernels in them (checks, builds) are counted but left out of the medians.
usage: kernel_timeline.py TRACE.csv
"""
import csv
import statistics
import sys

KINDS = [  # (short name, a substring of the demangled kernel name); the first match wins
    ("A+contact", "position_loop<"),  # refined below by its contact type
    ("B", "force_loop<"),
    ("side contact", "contact_beside_force_loop"),
    ("side contact+update", "contact_and_force_loop_update"),  # with the listed particles' loop B
    ("apply", "apply_contact_loads"),
    ("ordered sum", "sum_pairs_by_segment"),
    ("contact pass", "contact_pass"),
]


def kind_of(name):
    for short, key in KINDS:
        if key in name:
            if short == "A+contact":
                return "A" if "NoLoopContact" in name else "A+contact"
            return short
    return "other"


def main(path):
    with open(path) as f:
        rows = [
            (int(r["start_ns"]), int(r["end_ns"]), int(r["stream"]), kind_of(r["name"]), r["name"])
            for r in csv.DictReader(f)
        ]
    rows.sort()
    starts = [i for i, r in enumerate(rows) if r[3] in ("A", "A+contact")]
    steps = []
    for a, b in zip(starts, starts[1:]):
        kernels = rows[a:b]
        steps.append((kernels, rows[b][0] - rows[a][0]))
    # Phases: the steps of each contact placement; the plain steps (A+B) of a run of their own
    # (the SPH alone, or again at the end); and the plain steps interleaved with a placement's
    # (bench_sph_contact's blocks of 10 steps with the contact off, in the same state), each kind
    # gathered over the whole trace.
    phases = {}  # signature -> [steps]
    last_contact, since_contact, plain_runs, previous = None, 1000, 0, None
    for kernels, length in steps:
        kinds = [k[3] for k in kernels]
        # The ordered sum runs beside the next loop A, starting before or after it: a step may
        # hold none, one or two of them, so it does not mark the phase.
        marks = [k for k in kinds if k != "ordered sum"]
        signature = tuple(sorted(set(k for k in marks if k != "other")))
        clean = "other" not in marks and len(marks) == len(set(marks))
        if signature == ("A", "B"):
            since_contact += 1
            if since_contact <= 12:
                signature = ("A", "B", "contact off between blocks of " + "+".join(last_contact))
            else:
                if not (previous and "plain run" in previous[-1]):
                    plain_runs += 1
                signature = ("A", "B", f"plain run {plain_runs}")
        else:
            last_contact, since_contact = signature, 0
        previous = signature
        phases.setdefault(signature, []).append((kernels, length, clean))
    for signature, members in phases.items():
        if len(members) < 20:
            continue
        clean = [m for m in members if m[2]]
        if not clean:
            continue
        figures = {}

        def add(key, value):
            figures.setdefault(key, []).append(value / 1000.0)

        for kernels, length, _ in clean:
            by = {k[3]: k for k in kernels}
            add("step", length)
            a = by.get("A") or by.get("A+contact")
            add("loop A", a[1] - a[0])
            if "B" in by:
                b = by["B"]
                add("loop B", b[1] - b[0])
                add("A end -> B start", b[0] - a[1])
                tail_end = b[1]
                for kind in ("side contact", "side contact+update", "apply", "contact pass",
                             "ordered sum"):
                    if kind in by:
                        add(kind, by[kind][1] - by[kind][0])
                side = by.get("side contact") or by.get("side contact+update")
                if side:
                    add("A end -> side start", side[0] - a[1])
                    add("side end - B end", side[1] - b[1])
                if "apply" in by:
                    add("B end -> apply start", by["apply"][0] - b[1])
                    tail_end = by["apply"][1]
                add("last end -> next A", a[0] + length - tail_end)
        print(f"phase {'+'.join(signature)}: {len(members)} steps, {len(clean)} clean")
        for key, values in figures.items():
            print(f"  {key:22s} {statistics.median(values):9.2f} us")


if __name__ == "__main__":
    main(sys.argv[1])
