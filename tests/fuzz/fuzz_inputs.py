#!/usr/bin/env python3
"""Seeded fuzz test of vibrodem's input handling (issue 13); standard library only.

Mutates scene files (types, ranges, extreme numbers, unicode and bad bytes, truncation,
duplicates, nesting, the issue's classes: huge or tiny derived quantities, output paths at
devices, FIFOs, folders, missing folders) and corrupts checkpoints (truncation, byte flips,
zeroed and shuffled blocks), and runs each case against the vibrodem binary with a time limit.
A case fails on a signal, a sanitizer report, a hang (time limit), an exit code outside
{0, 2, 3}, or an exit 0 whose summary shows zero steps, an unfinished run or a non-finite energy.

  python3 fuzz_inputs.py --binary build/debug/vibrodem --source . --cases 300 --seed 1
Prints one line per failure (the case is kept under --keep) and a summary; exit 1 on failure.
"""
import argparse
import json
import math
import os
import random
import re
import shutil
import signal
import stat
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor

ALLOWED = {0, 2, 3}
SANITIZER = re.compile(rb"AddressSanitizer|UndefinedBehaviorSanitizer|runtime error:|LeakSanitizer|"
                       rb"Segmentation fault|HDF5-DIAG|terminate called|Assertion .* failed")

# A small, fast base scene holding every table (each case runs in well under a second).
BASE = """\
gravity = 1.0

[box]
width = 10.0
height = 30.0

[drive]
gamma = 2.0
omega = 1.0
phase = 0.0
ramp_periods = 0.5
move_side_walls = true

[contact]
k_n = 1e5
k_t = 1e3
gamma_n = 50.0
gamma_t = 50.0
mu = 0.6
clamp_normal = false

[wall]
mu = 0.6

[particles]
count = 40
diameter = 1.0
density = 1.2732395447351628
init = "crystal-a"
seed = 1
jitter = 1e-3
pour_height = 0.0
settle_speed = 1e-3
tracers = -1

[time]
periods = 0.05
steps_per_contact = 20
dt = 0.0
integrator = "velocity-verlet"

[neighbor]
skin = 0.2
resort_every = 10

[output]
file = "t.h5"
every = 0
frames_per_period = 40

[checkpoint]
file = "ck.h5"
every_periods = 0.02

[measure]
tracers = true
temperature = true
slip = true
order = true
phases_per_period = 16
transient_periods = 0.0
surface_depth = 5.0
slip_threshold = 0.2
slip_min_neighbors = 2
neighbor_cutoff = 1.2
hex_threshold = 0.7
square_threshold = 0.7

[safety]
max_overlap = 0.1
max_energy_growth = 0.0
"""

LIST_DISKS = """
[[particles.disk]]
x = -2.0
z = -10.0
vx = 1.0
[[particles.disk]]
x = 2.0
z = -10.0
vx = -1.0
diameter = 1.5
tracer = true
"""

EXTREME = ["0", "-0.0", "-1", "1", "2", "1e-300", "1e300", "-1e300", "5e-324", "1.7976931348623157e308",
           "inf", "-inf", "nan", "+nan", "9223372036854775807", "-9223372036854775808",
           "9223372036854775808", "2147483647", "2147483648", "-2147483649", "4294967296", "1e18",
           "1e-12", "1e12", "0.5", "1e6", "1e-6", "3.0e15", "123456789012", "0x7fffffffffffffff",
           "0b1", "0o777", "1_000_000", "1e", ".5", "5.", "--1", "1e+400", "1e-400"]
TYPES = ['"text"', '""', "true", "false", "[]", "[1, 2, 3]", "[[1], [2]]", '["a", 1]', "{}", "{ a = 1 }",
         "1979-05-27T07:32:00Z", "07:32:00", "1979-05-27", "'literal'", '"""multi\nline"""',
         '"\\u0000"', '"\\uD800"']
UNICODE = ["ü", "€", "\u202e", "\ufeff", "😀", "\u0000", "\x7f", "ǅ", "\u2028", "ａ", "ı"]
BAD_BYTES = [b"\xff", b"\xc3", b"\xed\xa0\x80", b"\x00", b"\xef\xbb\xbf", b"\r", b"\x1b[31m"]
# Devices only through a local node or a symlink: a regression must not be able to replace /dev/null.
PATHS = ['"chardev"', '"link_dev"', '"fifo"', '"adir"', '"adir/"', '"missing/x.h5"',
         '"link_loop"', '"link_dev"', '"link_ok.h5"', '""', '"."', '".."', '"/"', '"t.h5"', '"ck.h5"',
         '"' + "x" * 300 + '.h5"', '"a\\nb.h5"', '"~/x.h5"', '"fifo.tmp"']
# The classes: derived quantities that overflowed, hung, or ran 0 steps.
CLASSES = [("measure.transient_periods", ["1e300", "1e18", "1e12", "9e15"]),
           ("particles.pour_height", ["1e300", "1e12", "1e7"]),
           ("particles.diameter", ["1e-6", "1e-300", "1e-9", "1e6"]),
           ("box.width", ["1e300", "1e12", "1e7", "1e-300"]),
           ("box.height", ["1e300", "1e15", "1e7", "1e-300"]),
           ("time.periods", ["1e300", "1e20", "1e-300", "1e-9"]),
           ("time.duration", ["1e300", "1e-300", "1e-9"]),
           ("time.dt", ["1e-30", "1e-300", "1e-3", "1.0", "0.0014142135623730952"]),
           ("contact.k_n", ["1e300", "1e30", "1e-300"]),
           ("wall.k_n", ["1e300", "1e30", "1e-300"]),
           ("particles.density", ["1e-300", "1e300", "1e-30"]),
           ("drive.omega", ["1e6", "1e300", "1e-300", "1e4"]),
           ("drive.gamma", ["1e300", "1e30"]),
           ("drive.amplitude", ["1e300", "1e30"]),
           ("gravity", ["1e300", "0", "1e-300"]),
           ("particles.count", ["10000000", "2147483647", "0", "-1"]),
           ("output.every", ["9223372036854775807", "1", "-1"]),
           ("output.every_periods", ["1e300", "1e-300"]),
           ("output.frames_per_period", ["1000000", "1"]),
           ("checkpoint.every_periods", ["1e300", "1e-300", "1e-9"]),
           ("measure.phases_per_period", ["1000000", "1"]),
           ("time.steps_per_contact", ["1000000", "2"]),
           ("neighbor.skin", ["1e300", "1e-300"]),
           ("safety.max_energy_growth", ["1", "1e300"])]
KEYS = [k for k, _ in CLASSES] + ["drive.phase", "drive.ramp_periods", "contact.k_t", "contact.gamma_n",
                                  "contact.gamma_t", "contact.mu", "wall.gamma_n", "wall.mu", "particles.seed",
                                  "particles.jitter",
                                  "particles.tracers", "particles.settle_speed", "neighbor.resort_every",
                                  "output.compression", "output.phases", "measure.surface_depth",
                                  "measure.slip_threshold", "measure.slip_min_neighbors",
                                  "measure.neighbor_cutoff", "measure.hex_threshold", "safety.max_overlap",
                                  "particles.init", "time.integrator", "output.file", "checkpoint.file"]


def lines_of(text):
    return text.split("\n")


def set_key(text, key, value):
    """Sets a dotted key in the base text (replacing its line, or adding it to its table)."""
    table, _, leaf = key.rpartition(".")
    out, current, done = [], "", False
    for line in lines_of(text):
        m = re.match(r"^\[([a-z_.]+)\]", line)
        if m:
            if current == table and not done:
                out.append(f"{leaf} = {value}")
                done = True
            current = m.group(1)
        if not done and current == table and re.match(rf"^{re.escape(leaf)}\s*=", line):
            out.append(f"{leaf} = {value}")
            done = True
            continue
        out.append(line)
    if not done:
        out.append((f"[{table}]\n" if table else "") + f"{leaf} = {value}")
    return "\n".join(out)


def mutate_scene(rng):
    """One mutated scene: (bytes of the file, extra command-line arguments, what was done)."""
    text = BASE
    if rng.random() < 0.15:
        text = set_key(text, "particles.init", '"list"')
        text = set_key(text, "particles.count", "2") if rng.random() < 0.3 else re.sub(r"count = 40\n", "", text)
        text += LIST_DISKS
    if rng.random() < 0.1:
        text = set_key(text, "particles.init", '"random"')
        text = set_key(text, "particles.count", str(rng.choice([5, 20, 40])))
    if rng.random() < 0.1:
        text = set_key(text, "time.integrator", rng.choice(['"gear4"', '"semi-implicit-euler"']))
    done = []
    args = []
    for _ in range(rng.choice([1, 1, 1, 2, 2, 3, 5])):
        kind = rng.choice(["class", "class", "class", "extreme", "extreme", "type", "unicode", "bytes",
                           "truncate", "duplicate", "nest", "delete", "path", "path", "set", "garbage",
                           "swap", "unknown", "empty"])
        done.append(kind)
        if kind == "class":
            key, values = rng.choice(CLASSES)
            text = set_key(text, key, rng.choice(values))
        elif kind == "extreme":
            text = set_key(text, rng.choice(KEYS), rng.choice(EXTREME))
        elif kind == "type":
            text = set_key(text, rng.choice(KEYS), rng.choice(TYPES))
        elif kind == "unicode":
            ls = lines_of(text)
            i = rng.randrange(len(ls))
            j = rng.randrange(len(ls[i]) + 1)
            ls[i] = ls[i][:j] + rng.choice(UNICODE) + ls[i][j:]
            text = "\n".join(ls)
        elif kind == "bytes":
            data = text.encode()
            j = rng.randrange(len(data) + 1)
            return data[:j] + rng.choice(BAD_BYTES) + data[j:], args, done
        elif kind == "truncate":
            data = text.encode()
            return data[:rng.randrange(max(1, len(data)))], args, done
        elif kind == "duplicate":
            ls = lines_of(text)
            i = rng.randrange(len(ls))
            ls.insert(rng.randrange(len(ls) + 1), ls[i])
            text = "\n".join(ls)
        elif kind == "nest":
            depth = rng.choice([2, 10, 300, 2000])
            key = rng.choice(KEYS)
            value = rng.choice(["[" * depth + "1" + "]" * depth, "{a = " * min(depth, 50) + "1" + "}" * min(depth, 50),
                                "{ x = 1 }"])
            text = set_key(text, key, value) if rng.random() < 0.7 else text + f"\n[{key}.deeper.still]\nx = 1\n"
        elif kind == "delete":
            ls = lines_of(text)
            for _ in range(rng.randint(1, 20)):
                if ls:
                    del ls[rng.randrange(len(ls))]
            text = "\n".join(ls)
        elif kind == "path":
            text = set_key(text, rng.choice(["output.file", "checkpoint.file"]), rng.choice(PATHS))
            if rng.random() < 0.3:
                args += ["--summary", rng.choice(["chardev", "fifo", "adir", "missing/s.json", "link_loop"])]
            if rng.random() < 0.2:
                args += ["--output", rng.choice(["chardev", "fifo", "adir", "missing/t.h5", "link_dev"])]
        elif kind == "set":
            key = rng.choice(KEYS + ["nope.key", "box", "particles.disk.x", "", "=", "box.width.x"])
            args += ["--set", f"{key}={rng.choice(EXTREME + TYPES + ['', '=', ' 1 '])}"]
        elif kind == "garbage":
            text += "\n" + rng.choice(["[box]", "[[box]]", "[particles.disk]", "x = ", "= 1", "[", "]]", "a.b.c = 1",
                                       '"quoted key" = 1', "gravity = 1", "[wall]\n[wall]", "\t\t\v\f"])
        elif kind == "swap":
            ls = lines_of(text)
            i, j = rng.randrange(len(ls)), rng.randrange(len(ls))
            ls[i], ls[j] = ls[j], ls[i]
            text = "\n".join(ls)
        elif kind == "unknown":
            text = set_key(text, rng.choice(["box.depth", "drive.gama", "particle.count", "time.step"]), "1")
        elif kind == "empty":
            text = rng.choice(["", "\n", "# nothing\n", " ", "[box]\n"])
    return text.encode("utf-8", "surrogatepass"), args, done


def corrupt(data, rng):
    """A corrupted copy of a checkpoint and what was done to it."""
    data = bytearray(data)
    kind = rng.choice(["truncate", "flip", "flip", "flips", "zero", "garbage", "empty", "shuffle", "append"])
    if kind == "truncate":
        data = data[:rng.randrange(len(data))]
    elif kind == "flip":
        i = rng.randrange(len(data))
        data[i] ^= 1 << rng.randrange(8)
    elif kind == "flips":
        for _ in range(rng.randint(2, 64)):
            i = rng.randrange(len(data))
            data[i] = rng.randrange(256)
    elif kind == "zero":
        i = rng.randrange(len(data))
        n = rng.choice([8, 64, 512, 4096])
        data[i:i + n] = bytes(min(n, len(data) - i))
    elif kind == "garbage":
        data = bytearray(rng.randbytes(rng.choice([0, 8, 512, len(data)])))
    elif kind == "empty":
        data = bytearray()
    elif kind == "shuffle":
        n = rng.choice([512, 2048])
        blocks = [data[i:i + n] for i in range(0, len(data), n)]
        i, j = rng.randrange(len(blocks)), rng.randrange(len(blocks))
        blocks[i], blocks[j] = blocks[j], blocks[i]
        data = bytearray(b"".join(blocks))
    elif kind == "append":
        data += rng.randbytes(rng.choice([1, 100, 10000]))
    return bytes(data), kind


def prepare(folder):
    try:  # a character device of our own (as root), else a FIFO in its place
        os.mknod(os.path.join(folder, "chardev"), 0o666 | stat.S_IFCHR, os.makedev(1, 3))
    except OSError:
        os.mkfifo(os.path.join(folder, "chardev"))
    os.mkdir(os.path.join(folder, "adir"))
    os.mkfifo(os.path.join(folder, "fifo"))
    os.mkfifo(os.path.join(folder, "fifo.tmp"))
    os.symlink("link_loop2", os.path.join(folder, "link_loop"))
    os.symlink("link_loop", os.path.join(folder, "link_loop2"))
    os.symlink("/dev/null", os.path.join(folder, "link_dev"))
    os.symlink("adir/target.h5", os.path.join(folder, "link_ok.h5"))


def summary_problem(path, want_total=None):
    """Why an exit-0 summary is nonsense, or None."""
    try:
        s = json.load(open(path))
    except (OSError, ValueError) as e:
        return f"exit 0 but no readable summary ({e})"
    ke = s.get("kinetic_energy")
    if not isinstance(ke, (int, float)) or not math.isfinite(ke):
        return f"exit 0 with kinetic_energy = {ke!r}"
    if not isinstance(s.get("steps"), int) or s["steps"] <= 0:
        return f"exit 0 with steps = {s.get('steps')!r}"
    if s.get("completed") is not True:
        return "exit 0 but completed is not true"
    return None


class Runner:
    def __init__(self, binary, timeout, budget, keep):
        self.binary, self.timeout, self.budget, self.keep = binary, timeout, budget, keep

    def call(self, args, cwd, timeout=None):
        env = dict(os.environ)
        env.setdefault("ASAN_OPTIONS", "detect_leaks=0")
        env["ASAN_OPTIONS"] += ":abort_on_error=0:exitcode=99"
        env.setdefault("UBSAN_OPTIONS", "print_stacktrace=1:halt_on_error=1:exitcode=98")
        start = time.monotonic()
        try:
            p = subprocess.run([self.binary] + args, cwd=cwd, stdin=subprocess.DEVNULL, capture_output=True,
                               timeout=timeout or self.timeout, env=env, start_new_session=True)
        except subprocess.TimeoutExpired as e:
            return None, (e.stderr or b""), time.monotonic() - start
        return p.returncode, p.stdout + p.stderr, time.monotonic() - start

    def judge(self, rc, output, what):
        if rc is None:
            return f"hang (no exit within {self.timeout} s): {what}"
        if rc < 0:
            return f"killed by signal {signal.Signals(-rc).name}: {what}"
        if SANITIZER.search(output):
            return f"sanitizer report or crash text (exit {rc}): {what}: " + \
                SANITIZER.search(output).group(0).decode(errors="replace")
        if rc not in ALLOWED:
            return f"exit code {rc} not in {{0, 2, 3}}: {what}"
        return None

    def scene_case(self, n, seed):
        rng = random.Random(seed * 1_000_003 + n)
        data, extra, done = mutate_scene(rng)
        folder = tempfile.mkdtemp(prefix=f"fuzz{n}_")
        try:
            prepare(folder)
            with open(os.path.join(folder, "scene.toml"), "wb") as f:
                f.write(data)
            what = f"scene case {n} ({'+'.join(done)}; args {extra})"
            info_args = ["info", "scene.toml"] + [a for i, a in enumerate(extra)
                                                  if a == "--set" or (i > 0 and extra[i - 1] == "--set")]
            rc, out, _ = self.call(info_args, folder, timeout=min(self.timeout, 60))
            problem = self.judge(rc, out, what + " [info]")
            ran = False
            if problem is None and rc == 0:
                try:
                    info = json.loads(out[:out.rfind(b"}") + 1] or b"{}")
                except ValueError:
                    info = {}
                cost = float(info.get("total_steps", 0)) * float(info.get("particles", 0))
                if b'"random"' in data or b"random" in " ".join(extra).encode():
                    dt = float(info.get("dt", 1) or 1)
                    cost += 300 / dt * float(info.get("particles", 0))  # settling the pour
                if cost <= self.budget:
                    ran = True
                    rc, out, _ = self.call(["run", "scene.toml", "--quiet", "--threads", "1"] + extra +
                                           ["--summary", "summary.json"] * ("--summary" not in extra), folder)
                    problem = self.judge(rc, out, what + " [run]")
                    if problem is None and rc == 0 and "--summary" not in extra:
                        problem = summary_problem(os.path.join(folder, "summary.json"))
                        if problem:
                            problem += ": " + what
                    for name in ("fifo", "fifo.tmp", "chardev"):
                        mode = os.lstat(os.path.join(folder, name)).st_mode
                        if problem is None and not (stat.S_ISFIFO(mode) or stat.S_ISCHR(mode)):
                            problem = f"{name} was replaced by a regular file: " + what
            if problem and self.keep:
                dest = os.path.join(self.keep, f"scene_{n}")
                shutil.rmtree(dest, ignore_errors=True)
                shutil.copytree(folder, dest, symlinks=True, ignore=shutil.ignore_patterns("fifo", "fifo.tmp"))
                with open(os.path.join(dest, "output.txt"), "wb") as f:
                    f.write(out)
            return problem, ran, rc
        finally:
            shutil.rmtree(folder, ignore_errors=True)

    def checkpoint_case(self, n, seed, good):
        rng = random.Random(seed * 2_000_003 + n)
        data, kind = corrupt(good, rng)
        folder = tempfile.mkdtemp(prefix=f"fuzzck{n}_")
        try:
            with open(os.path.join(folder, "in.ck.h5"), "wb") as f:
                f.write(data)
            what = f"checkpoint case {n} ({kind})"
            args = ["resume", "in.ck.h5", "--quiet", "--threads", "1", "--output", "r.h5", "--checkpoint", "r.ck.h5",
                    "--summary", "summary.json"]
            if rng.random() < 0.5:
                args += ["--periods", rng.choice(["0.06", "0.08"])]
            rc, out, _ = self.call(args, folder)
            problem = self.judge(rc, out, what)
            if problem is None and rc == 0:
                problem = summary_problem(os.path.join(folder, "summary.json"))
                if problem:
                    problem += ": " + what
            if problem and self.keep:
                dest = os.path.join(self.keep, f"checkpoint_{n}")
                shutil.rmtree(dest, ignore_errors=True)
                shutil.copytree(folder, dest)
                with open(os.path.join(dest, "output.txt"), "wb") as f:
                    f.write(out)
            return problem, True, rc
        finally:
            shutil.rmtree(folder, ignore_errors=True)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--binary", required=True)
    ap.add_argument("--cases", type=int, default=300, help="scene cases (checkpoint cases: a quarter of these)")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--timeout", type=float, default=120, help="seconds per case before it counts as a hang")
    ap.add_argument("--budget", type=float, default=2e6, help="particle-steps a case may run (else info only)")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--keep", default="", help="folder to keep failing cases in")
    opts = ap.parse_args()
    binary = os.path.abspath(opts.binary)
    runner = Runner(binary, opts.timeout, opts.budget, opts.keep and os.path.abspath(opts.keep))
    if opts.keep:
        os.makedirs(opts.keep, exist_ok=True)
    start = time.monotonic()

    # A good checkpoint to corrupt.
    base = tempfile.mkdtemp(prefix="fuzzbase_")
    with open(os.path.join(base, "scene.toml"), "w") as f:
        f.write(BASE)
    rc, out, _ = runner.call(["run", "scene.toml", "--quiet", "--threads", "1"], base)
    if rc != 0 or not os.path.exists(os.path.join(base, "ck.h5")):
        print(f"fuzz: FAIL: the base scene does not run (exit {rc}): {out[-2000:].decode(errors='replace')}")
        return 1
    good = open(os.path.join(base, "ck.h5"), "rb").read()
    shutil.rmtree(base, ignore_errors=True)

    jobs = [("scene", n) for n in range(opts.cases)] + [("checkpoint", n) for n in range(max(1, opts.cases // 4))]
    failures, ran, codes = [], 0, {}

    def one(job):
        kind, n = job
        if kind == "scene":
            return runner.scene_case(n, opts.seed)
        return runner.checkpoint_case(n, opts.seed, good)

    with ThreadPoolExecutor(max_workers=opts.jobs) as pool:
        for problem, did_run, rc in pool.map(one, jobs):
            ran += did_run
            codes[rc] = codes.get(rc, 0) + 1
            if problem:
                failures.append(problem)
                print("fuzz: FAIL:", problem, flush=True)
    elapsed = time.monotonic() - start
    print(f"fuzz: {len(jobs)} cases ({opts.cases} scenes, {len(jobs) - opts.cases} checkpoints, seed {opts.seed}), "
          f"{ran} run past validation, exit codes {dict(sorted((str(k), v) for k, v in codes.items()))}, "
          f"{len(failures)} failure(s), {elapsed:.0f} s")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
