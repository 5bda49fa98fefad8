"""The scene-fuzz corpus (ctest label hostile): mutations of every shipped scene (deleted keys,
wrong types, out-of-range, huge and non-finite numbers, duplicated tables, truncation, binary
garbage, a huge array), made from a fixed seed, each run through `sph_solver --check`,
`fem_solver --check` and, for some, the launcher's `--check`. Each program must end within its
timeout with 0 or 2 (never 1, never a signal), a refusal must name the file and a line or key,
and the mutations that are always wrong must be refused by at least one program."""

import concurrent.futures
import os
import random
import re
import shutil
import subprocess
import sys
import tempfile
import unittest
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
BIN = Path(os.environ.get("COSIM_BIN", ROOT / "build" / "cpu" / "bin"))
SCENES = sorted((ROOT / "launch" / "scenes").glob("*.toml"))
SEED = 19
TIMEOUT = 60  # [s] per program (a check takes well under one; a mesh made by gmsh a few)

KEY_LINE = re.compile(r"^(\s*)([A-Za-z0-9_]+)(\s*=\s*)(.+?)(\s*(#.*)?)$")
NUMBER = re.compile(r"^[-+]?(\d[\d_]*)?\.?\d*([eE][-+]?\d+)?$")


def key_lines(lines, numeric=False):
    """Indices of the `key = value` lines (with a number as the value: numeric)."""
    out = []
    for i, line in enumerate(lines):
        m = KEY_LINE.match(line)
        if m and (not numeric or (NUMBER.match(m.group(4)) and any(c.isdigit() for c in m.group(4)))):
            out.append(i)
    return out


def replace_value(lines, i, value):
    m = KEY_LINE.match(lines[i])
    return lines[:i] + [f"{m.group(1)}{m.group(2)}{m.group(3)}{value}"] + lines[i + 1:], m.group(2)


def mutations(text, rng):
    """(name, mutated bytes, must be refused, key it names or None) for one scene."""
    lines = text.splitlines()
    numeric = key_lines(lines, numeric=True)
    keys = key_lines(lines)
    tables = [i for i, l in enumerate(lines) if re.match(r"^\[[A-Za-z0-9_.]+\]\s*(#.*)?$", l)]
    out = []
    i = rng.choice(keys)
    out.append(("delete-key", "\n".join(lines[:i] + lines[i + 1:]), False, None))
    for name, value in (("wrong-type", '"not a number"'), ("nan", "nan"), ("inf", "inf"),
                        ("minus-inf", "-inf"), ("huge", "1e308"), ("out-of-range", "-1e30"),
                        ("tiny", "1e-300")):
        mutated, key = replace_value(lines, rng.choice(numeric), value)
        refused = name in ("wrong-type", "nan", "inf", "minus-inf")
        out.append((name, "\n".join(mutated), refused, key if refused else None))
    if tables:
        i = rng.choice(tables)
        out.append(("duplicated-table", "\n".join(lines + [lines[i], "x_duplicate = 1"]), True, None))
    cut = rng.randrange(len(text) // 4, len(text))
    out.append(("truncated", text[:cut], False, None))
    out.append(("binary-garbage", bytes(rng.randrange(256) for _ in range(2048)), True, None))
    garbled = bytearray(text.encode())
    for _ in range(8):
        garbled[rng.randrange(len(garbled))] = rng.choice(b"\x00\xff[]=\"'\n")
    out.append(("garbled-bytes", bytes(garbled), False, None))
    # A huge array where a number belongs: 2 x 10^5 elements (0.8 MB of text).
    mutated, key = replace_value(lines, rng.choice(numeric), "[" + ",".join(["1.5"] * 200000) + "]")
    out.append(("huge-array", "\n".join(mutated), True, key))
    if tables:  # a table made a number: its keys fall into the table before it
        i = rng.choice(tables)
        name = lines[i].strip().strip("[]").split(".")[-1]
        out.append(("table-as-value", "\n".join(lines[:i] + [f"{name} = 5"] + lines[i + 1:]), True, None))
    out.append(("unknown-key", "\n".join(lines + ["fuzz_unknown_key = 1"]), True, "fuzz_unknown_key"))
    return [(n, t.encode() if isinstance(t, str) else t, r, k) for n, t, r, k in out]


def candidates(path, folder):
    """The checks a scene may go through: the SPH side alone or coupled, the FEM side."""
    sph = [str(BIN / "sph_solver"), "--scene", str(path), "--check"]
    return [sph, sph + ["--endpoint", f"ipc://{folder}/check.sock"],
            [str(BIN / "fem_solver"), "--scene", str(path), "--check"]]


def launcher(path, folder):
    return [sys.executable, str(ROOT / "launch" / "cosim.py"), str(path), "--check", "--out",
            str(folder / "out")]


def names_line_or_key(text, file_name):
    """The refusal names a line (file:N, the TOML parser's "at line N" or "at end of document")
    or a key or table (a dotted key, [table]) besides the file."""
    if re.search(rf"{re.escape(file_name)}:\d+", text) or re.search(r"at line \d+|at end of document", text):
        return True
    rest = text.replace(file_name, "")
    return re.search(r"\b[a-z_]+(\[\d+\])?\.[a-z_]+\b|\[[a-z_.]+\]", rest) is not None


def run(command):
    try:
        result = subprocess.run(command, capture_output=True, timeout=TIMEOUT, cwd=ROOT,
                                env=dict(os.environ, COSIM_BIN=str(BIN), OMP_NUM_THREADS="1"))
    except subprocess.TimeoutExpired:
        return "hang", ""
    return result.returncode, (result.stdout + result.stderr).decode(errors="replace")


class SceneFuzz(unittest.TestCase):
    def test_mutated_scenes(self):
        folder = Path(tempfile.mkdtemp(prefix="cosim-scene-fuzz-"))
        self.addCleanup(shutil.rmtree, folder, ignore_errors=True)
        rng = random.Random(SEED)
        # The checks each shipped scene passes as shipped (the others are not for it: a rigid-tool
        # scene is no FEM scene): its mutations go through those.
        baseline = {}
        for scene in SCENES:
            copy = folder / f"{scene.stem}.toml"
            shutil.copy(scene, copy)
            indices = [i for i, c in enumerate(candidates(copy, folder)) if run(c)[0] == 0]
            self.assertTrue(indices, f"{scene.name}: no check accepts the shipped scene")
            baseline[scene.stem] = indices
        jobs = []  # (scene, mutation, file, must be refused, key, commands)
        for scene in SCENES:
            text = scene.read_text()
            for n, (name, data, refused, key) in enumerate(mutations(text, rng)):
                path = folder / f"{scene.stem}.{name}.toml"
                path.write_bytes(data)
                commands = [candidates(path, folder)[i] for i in baseline[scene.stem]]
                # The launcher parses the scene itself first: every other mutation goes through it.
                if n % 2 == 0 or name in ("binary-garbage", "table-as-value"):
                    commands.append(launcher(path, folder))
                jobs.append((scene.stem, name, path, refused, key, commands))
        runs = [(job, command) for job in jobs for command in job[5]]
        with concurrent.futures.ThreadPoolExecutor(max_workers=2) as pool:
            results = list(pool.map(lambda r: run(r[1]), runs))
        by_job = {}
        for (job, command), (code, text) in zip(runs, results):
            by_job.setdefault(job[:3], []).append((Path(command[0]).name if "cosim.py" not in
                                                   command[1] else "cosim.py", code, text))
        counts = {}
        for (stem, name, path), outcomes in by_job.items():
            refused, key = next((j[3], j[4]) for j in jobs if j[2] == path)
            for program, code, text in outcomes:
                counts[code] = counts.get(code, 0) + 1
                with self.subTest(scene=stem, mutation=name, program=program):
                    self.assertIn(code, (0, 2), f"{program} on {path.name}: exit {code}\n{text[-2000:]}")
                    if code == 2:
                        self.assertIn(path.name, text, f"{program}: the message names no file\n{text[-2000:]}")
                        self.assertTrue(names_line_or_key(text, path.name),
                                        f"{program}: the message names no line or key\n{text[-2000:]}")
                    if key and code == 2:
                        self.assertIn(key, text, f"{program}: the refusal does not name {key}\n{text[-2000:]}")
            if refused:
                with self.subTest(scene=stem, mutation=name):
                    self.assertIn(2, [code for _, code, _ in outcomes],
                                  f"{path.name}: no program refused it: " +
                                  "; ".join(f"{p} {c}" for p, c, _ in outcomes))
        print(f"{len(jobs)} mutations, {len(runs)} checks: exit codes {counts}", flush=True)


if __name__ == "__main__":
    unittest.main(verbosity=2)
