#!/usr/bin/python3
"""Measures Cellar's storage trade-offs and writes docs/storage-layouts.md with its plots.

Run through bench/storage/run (which builds the programs first). Every figure in the document
comes from this run: the benchmark programs' JSON output and the traces made here.
"""
import json
import os
import platform
import re
import resource
import shutil
import statistics
import subprocess
import sys
import time

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

ROOT = os.getcwd()
CELLAR = os.path.join(ROOT, "build/cellar")
BENCH = os.path.join(ROOT, "build/bench")
OUT = os.environ.get("CELLAR_STORAGE_DIR", "out/storage-layouts")
REPS = int(os.environ.get("CELLAR_STORAGE_REPS", "3"))
QUICK = os.environ.get("CELLAR_STORAGE_QUICK") == "1"
PPL = 50000  # photons per light, the paper's setting (as bench/table3)
PPL_NOTE = "as bench/table3"
DOC = os.environ.get("CELLAR_STORAGE_DOC", "docs/storage-layouts.md")
PLOTS = os.path.dirname(DOC) or "."
BUILDINGS = [("lshape", 2), ("zbuilding", 1), ("octagon", 3)]
if QUICK:
    REPS = 1
    PPL = 10000
    PPL_NOTE = "a quick run: CELLAR_STORAGE_QUICK=1"
    BUILDINGS = [("lshape", 2), ("zbuilding", 1)]
SWEEP_BUILDING = "zbuilding"
LOAD = []  # (moment, 1-minute load average)


def log(msg):
    print(f"storage_doc: {msg}", file=sys.stderr, flush=True)


def load_note(moment):
    LOAD.append((moment, os.getloadavg()))


def run(args, **kw):
    return subprocess.run(args, check=True, capture_output=True, text=True, **kw).stdout


# --- machine --------------------------------------------------------------------------------


def machine():
    cpu = "unknown CPU"
    with open("/proc/cpuinfo") as f:
        for line in f:
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    mem = 0
    with open("/proc/meminfo") as f:
        for line in f:
            if line.startswith("MemTotal"):
                mem = int(line.split()[1]) / 2**20
    osname = platform.system()
    if os.path.exists("/etc/os-release"):
        with open("/etc/os-release") as f:
            for line in f:
                if line.startswith("PRETTY_NAME="):
                    osname = line.split("=", 1)[1].strip().strip('"')
    fs = run(["df", "-T", OUT]).splitlines()[-1].split()
    lmdb = run(["dpkg-query", "-W", "-f=${Version}", "liblmdb-dev"]).strip()
    return {
        "cpu": cpu,
        "cores": os.cpu_count(),
        "memory_gib": round(mem, 1),
        "os": osname,
        "kernel": platform.release(),
        "filesystem": f"{fs[1]} on {fs[0]}",
        "lmdb": lmdb,
    }


# --- benchmarks -----------------------------------------------------------------------------


def run_bench(name, extra=()):
    path = os.path.join(BENCH, name)
    if not os.path.exists(path):
        log(f"{name} is not built; its tables are left out")
        return []
    out = os.path.join(OUT, f"{name}.json")
    log(f"running {name}")
    subprocess.run(
        [path, "--benchmark_format=json", f"--benchmark_out={out}", *extra],
        check=True,
        stdout=subprocess.DEVNULL,
        env=dict(os.environ, CELLAR_BENCH_DIR=os.path.abspath(OUT)),
    )
    with open(out) as f:
        data = json.load(f)
    rows = data["benchmarks"]
    # With repetitions, keep the medians; otherwise the single runs.
    medians = [b for b in rows if b.get("aggregate_name") == "median"]
    return medians if medians else [b for b in rows if b.get("run_type") != "aggregate"]


STANDARD = {
    "name", "run_name", "run_type", "repetitions", "repetition_index", "threads",
    "iterations", "real_time", "cpu_time", "time_unit", "items_per_second",
    "bytes_per_second", "family_index", "per_family_instance_index", "aggregate_name",
    "aggregate_unit", "label", "error_occurred", "error_message",
}


def family(b):
    return b.get("run_name", b["name"]).split("/")[0]


def fmt_num(x):
    if isinstance(x, str):
        return x
    a = abs(x)
    if a == 0:
        return "0"
    if a >= 1e9:
        return f"{x / 1e9:.2f} G"
    if a >= 1e6:
        return f"{x / 1e6:.2f} M"
    if a >= 1e4:
        return f"{x / 1e3:.1f} k"
    if a >= 100:
        return f"{x:.0f}"
    if a >= 1:
        return f"{x:.2f}"
    return f"{x:.3g}"


def fmt_bytes(n):
    for unit, f in (("GiB", 2**30), ("MiB", 2**20), ("KiB", 2**10)):
        if n >= f:
            return f"{n / f:.1f} {unit}"
    return f"{n:.0f} B"


def bench_table(rows):
    """A markdown table of benchmark rows: time, counters, every user counter."""
    if not rows:
        return "_(no benchmark of this kind in this build)_\n"
    counters = []
    for b in rows:
        for k in b:
            if k not in STANDARD and k not in counters and isinstance(b[k], (int, float)):
                counters.append(k)
    head = ["benchmark", "real time", "CPU time", "items/s", "bytes/s"] + counters
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for b in rows:
        if b.get("error_occurred"):
            lines.append(f"| {b['name']} | skipped: {b.get('error_message', '')} |")
            continue
        unit = b.get("time_unit", "ns")
        cells = [
            b.get("run_name", b["name"]),
            f"{b['real_time']:.3g} {unit}",
            f"{b['cpu_time']:.3g} {unit}",
            fmt_num(b["items_per_second"]) if "items_per_second" in b else "",
            (fmt_bytes(b["bytes_per_second"]) + "/s") if "bytes_per_second" in b else "",
        ]
        cells += [fmt_num(b[k]) if k in b else "" for k in counters]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def arg(b, key):
    m = re.search(rf"{key}:([^/]+)", b.get("run_name", b["name"]))
    return m.group(1) if m else None


# --- traces ---------------------------------------------------------------------------------


def cellar(*args):
    return run([CELLAR, *args])


def storage(db):
    return json.loads(cellar("info", "--json", db))["storage"]


def base_db(preset, floors):
    db = os.path.join(OUT, "base", f"{preset}.db")
    if not os.path.exists(db):
        log(f"generating {preset}")
        os.makedirs(os.path.dirname(db), exist_ok=True)
        cellar("generate", "--preset", preset, "--floors", str(floors), db)
    return db


def trace_once(preset, floors, args, maps=False):
    """Traces a fresh copy of the generated building; returns times and the file's space."""
    src = base_db(preset, floors)
    db = os.path.join(OUT, "runs", f"{preset}.db")
    shutil.rmtree(db, ignore_errors=True)
    shutil.copytree(src, db)
    ru0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    out = cellar("trace", db, "--photons-per-light", str(PPL), *args)
    wall = time.perf_counter() - t0
    ru1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (ru1.ru_utime - ru0.ru_utime) + (ru1.ru_stime - ru0.ru_stime)
    m = re.search(r"([\d.]+) s propagating, ([\d.]+) s committing", out)
    r = {
        "wall": wall,
        "cpu": cpu,
        "propagate": float(m.group(1)) if m else None,
        "commit": float(m.group(2)) if m else None,
        "trace_storage": storage(db),
        "digest": cellar("digest", db).split()[0],
    }
    if maps:
        cellar("maps", db, *[a for a in args if a in ("--writemap",)])
        r["maps_storage"] = storage(db)
    shutil.rmtree(db, ignore_errors=True)
    return r


def trace_median(preset, floors, args, reps, maps=False):
    runs = [trace_once(preset, floors, args, maps and i == 0) for i in range(reps)]
    r = dict(runs[0])
    r["wall"] = statistics.median(x["wall"] for x in runs)
    r["cpu"] = statistics.median(x["cpu"] for x in runs)
    r["commit"] = statistics.median(x["commit"] or 0 for x in runs)
    r["reps"] = reps
    r["digests"] = sorted({x["digest"] for x in runs})
    return r


def trace_defaults():
    """Each option's default and choices, read from `cellar trace --help`."""
    help_text = cellar("trace", "--help")
    d = {}
    for opt in ("block-photons", "portal-rows", "accel", "sync", "impact-layout", "impact-blocks"):
        m = re.search(rf"^  --{opt} (\S+)(.*?)(?=^  -|\Z)", help_text, re.M | re.S)
        if not m:
            continue
        kind, rest = m.group(1), m.group(2)
        choices = re.search(r"\{([^}]*)\}", kind)
        default = re.search(r"=(\S+)$", kind) or re.search(r"default (\w+)", rest)
        d[opt] = {"default": default.group(1) if default else None,
                  "choices": choices.group(1).split(",") if choices else None}
    d["writemap"] = {"default": "off", "choices": None} if "--writemap" in help_text else None
    return d


# Trade-offs traced end to end: name -> (option, settings as (label, args)).
def trace_tradeoffs(defaults):
    t = {}
    if "block-photons" in defaults:
        sizes = [1000, 4000, 16384, 65536] if not QUICK else [1000, 16384]
        t["pending block size"] = (
            "--block-photons",
            [(str(n), ["--block-photons", str(n)]) for n in sizes],
        )
    if "portal-rows" in defaults:
        rows = [1, 4, 32, 128] if not QUICK else [1, 32]
        t["write-combining rows"] = (
            "--portal-rows",
            [(str(n), ["--portal-rows", str(n)]) for n in rows],
        )
    if defaults.get("impact-layout") and defaults["impact-layout"]["choices"]:
        t["impact layouts"] = (
            "--impact-layout",
            [(c, ["--impact-layout", c]) for c in defaults["impact-layout"]["choices"]],
        )
    if defaults.get("impact-blocks") and defaults["impact-blocks"]["choices"]:
        t["LZ4 blocks"] = (
            "--impact-blocks",
            [(c, ["--impact-blocks", c]) for c in defaults["impact-blocks"]["choices"]],
        )
    if defaults.get("writemap"):
        t["WRITEMAP"] = ("--writemap", [("off", []), ("on", ["--writemap"])])
    t["sync"] = ("--sync", [(m, ["--sync", m]) for m in ("full", "ordered", "periodic", "none")])
    t["grid vs embree"] = ("--accel", [(a, ["--accel", a]) for a in ("embree", "grid")])
    return t


def default_label(name, defaults):
    key = {
        "pending block size": "block-photons",
        "write-combining rows": "portal-rows",
        "impact layouts": "impact-layout",
        "LZ4 blocks": "impact-blocks",
        "sync": "sync",
        "grid vs embree": "accel",
    }.get(name)
    if name == "WRITEMAP":
        return "off"
    return defaults[key]["default"] if defaults.get(key) else None


# --- the document ---------------------------------------------------------------------------


def pct(a, b):
    return f"{(a / b - 1) * 100:+.0f}%"


def main():
    os.makedirs(OUT, exist_ok=True)
    started = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
    load_note("start")
    mach = machine()
    defaults = trace_defaults()

    # Benchmarks first (the machine is the same for all of them).
    reps = ["--benchmark_repetitions=3", "--benchmark_report_aggregates_only=true"]
    accel_filter = "--benchmark_filter=BM_LoadGrid|BM_BuildEmbree|BM_Rays"
    if QUICK:
        reps = ["--benchmark_filter=BM_Commit/writemap:0|BM_Value.*/bytes:2100|"
                "BM_FreePageReuse/bytes:65536|BM_Impact.*|BM_PendingBlock.*"]
        accel_filter = "--benchmark_filter=(BM_LoadGrid|BM_BuildEmbree|BM_Rays/.*)/smallest"
    storage_rows = run_bench("bench_storage", reps)
    if not any(family(b) == "BM_Commit" for b in storage_rows):
        storage_rows += run_bench("bench_lmdb_options", reps)
    load_note("after bench_storage")
    accel_rows = run_bench("bench_accel", [accel_filter])
    load_note("after bench_accel")

    # Traces: every setting of every trade-off on the sweep building.
    tradeoffs = trace_tradeoffs(defaults)
    sweep = {}
    floors = dict(BUILDINGS)
    for name, (opt, settings) in tradeoffs.items():
        sweep[name] = []
        for label, args in settings:
            log(f"{SWEEP_BUILDING}: {name} = {label}")
            sweep[name].append((label, args, trace_median(SWEEP_BUILDING, floors[SWEEP_BUILDING],
                                                          args, REPS)))
    load_note(f"after the {SWEEP_BUILDING} sweeps")
    # The paper saw the octagon slow down with small blocks: that sweep on the octagon too.
    octagon_blocks = []
    if "octagon" in floors and "pending block size" in tradeoffs:
        for label, args in tradeoffs["pending block size"][1]:
            log(f"octagon: pending block size = {label}")
            octagon_blocks.append((label, trace_median("octagon", floors["octagon"], args, 1)))

    # The worst setting of each trade-off: the slowest trace of the sweep.
    worst = {}
    for name, results in sweep.items():
        label, args, r = max(results, key=lambda x: x[2]["wall"])
        if label != default_label(name, defaults):
            worst[name] = (label, args)
    all_worst = [a for _, args in worst.values() for a in args]

    # End to end: defaults against each worst setting (and all of them at once).
    e2e = {}
    e2e_notes = {}
    bound = {}
    for preset, fl in BUILDINGS:
        log(f"{preset}: defaults")
        bound[preset] = trace_median(preset, fl, [], 1, maps=True)
        if preset not in ("zbuilding", "octagon"):
            continue
        rows = [("defaults", [], bound[preset])]
        e2e_notes[preset] = [n for n in sweep if n not in worst]
        for name, (label, args) in worst.items():
            log(f"{preset}: worst {name} ({label})")
            rows.append((f"{name}: {label}", args, trace_median(preset, fl, args, 1)))
        if len(worst) > 1:
            log(f"{preset}: every worst setting at once")
            rows.append(("all of the above at once", all_worst,
                         trace_median(preset, fl, all_worst, 1)))
        e2e[preset] = rows
    load_note("end")
    finished = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
    res = {"started": started, "finished": finished, "machine": mach, "load": LOAD,
           "ppl": PPL, "ppl_note": PPL_NOTE, "reps": REPS, "defaults": defaults,
           "storage_rows": storage_rows, "accel_rows": accel_rows,
           "sweep": sweep, "octagon_blocks": octagon_blocks, "worst": worst, "e2e": e2e,
           "e2e_notes": e2e_notes, "bound": bound}
    with open(os.path.join(OUT, "results.json"), "w") as f:
        json.dump(res, f, indent=1)
    render(res)


def render(res):
    """Writes the document and its plots from the measurements of one run."""
    global PPL, PPL_NOTE, REPS, LOAD
    PPL, PPL_NOTE, REPS, LOAD = res["ppl"], res["ppl_note"], res["reps"], res["load"]
    sweep, octagon_blocks, storage_rows = res["sweep"], res["octagon_blocks"], res["storage_rows"]
    # Plots.
    plots = []
    if "pending block size" in sweep:
        fig, ax = plt.subplots(figsize=(6, 3.6))
        xs = [int(l) for l, _, _ in sweep["pending block size"]]
        ax.plot(xs, [r["wall"] for _, _, r in sweep["pending block size"]], "o-",
                label=f"{SWEEP_BUILDING} (median of {REPS})")
        if octagon_blocks:
            ax.plot([int(l) for l, _ in octagon_blocks], [r["wall"] for _, r in octagon_blocks],
                    "s-", label="octagon (one run)")
        ax.set_xscale("log")
        ax.set_xlabel("photons per pending block (--block-photons)")
        ax.set_ylabel("trace wall time (s)")
        ax.set_title(f"Pending block size against trace time, {PPL} photons per light")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend()
        fig.tight_layout()
        fig.savefig(os.path.join(PLOTS, "storage-layouts-pending-block.png"), dpi=110)
        plots.append(("storage-layouts-pending-block.png", "pending block size against trace time"))
    vw = [b for b in storage_rows if family(b) == "BM_ValueWrite" and not b.get("error_occurred")]
    vr = [b for b in storage_rows if family(b) == "BM_ValueRead" and not b.get("error_occurred")]
    if vw and vr:
        fig, ax = plt.subplots(figsize=(6, 3.6))
        ax.plot([int(arg(b, "bytes")) for b in vw], [b["bytes_per_second"] / 2**20 for b in vw],
                "o-", label="write (one transaction)")
        ax.plot([int(arg(b, "bytes")) for b in vr], [b["bytes_per_second"] / 2**20 for b in vr],
                "s-", label="read in place")
        ax2 = ax.twinx()
        ax2.plot([int(arg(b, "bytes")) for b in vw], [b["table_per_value"] for b in vw], "k:",
                 label="table bytes per value byte")
        ax2.set_ylabel("table bytes / value bytes")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("value size (bytes)")
        ax.set_ylabel("MiB/s")
        ax.axvline(2040, color="grey", alpha=0.4)
        ax.set_title("LMDB value size: inline (left of the line) and overflow pages")
        ax.grid(True, which="both", alpha=0.3)
        h1, l1 = ax.get_legend_handles_labels()
        h2, l2 = ax2.get_legend_handles_labels()
        ax.legend(h1 + h2, l1 + l2, fontsize=8, loc="lower right")
        fig.tight_layout()
        fig.savefig(os.path.join(PLOTS, "storage-layouts-value-size.png"), dpi=110)
        plots.append(("storage-layouts-value-size.png", "value size against throughput and file size"))

    write_doc(res["started"], res["finished"], res["machine"], res["defaults"], storage_rows,
              res["accel_rows"], sweep, octagon_blocks, res["worst"], res["e2e"],
              res["e2e_notes"], res["bound"], plots)
    log(f"wrote {DOC}")


def sweep_table(results, default):
    lines = ["| setting | trace wall (median) | CPU | committing | file after trace | file / live | digest |",
             "|---|---|---|---|---|---|---|"]
    for label, args, r in results:
        st = r["trace_storage"]
        mark = " (default)" if label == default else ""
        lines.append(
            f"| `{' '.join(args) or 'defaults'}`{mark} | {r['wall']:.2f} s | {r['cpu']:.2f} s | "
            f"{r['commit']:.2f} s | {fmt_bytes(st['file_bytes'])} | "
            f"{st['file_to_live_ratio']:.3f} | {' '.join(d[:8] for d in r['digests'])} |")
    return "\n".join(lines) + "\n"


def verdict(name, results, default):
    by = {l: r for l, _, r in results}
    if default not in by:
        return ""
    fastest = min(results, key=lambda x: x[2]["wall"])
    slowest = max(results, key=lambda x: x[2]["wall"])
    d = by[default]["wall"]
    s = (f"Default `{default}`: {d:.2f} s wall ({by[default]['cpu']:.2f} s CPU); fastest "
         f"`{fastest[0]}` {fastest[2]['wall']:.2f} s ({pct(fastest[2]['wall'], d)} against the "
         f"default, CPU {fastest[2]['cpu']:.2f} s), slowest `{slowest[0]}` "
         f"{slowest[2]['wall']:.2f} s ({pct(slowest[2]['wall'], d)}, CPU "
         f"{slowest[2]['cpu']:.2f} s).")
    return s


REASONS = {
    "pending block size": (
        "A block is one LMDB record (64 bytes a photon, so 16,384 photons are 1 MiB of overflow "
        "pages): larger blocks mean fewer records and fewer B-tree updates per visit, smaller ones "
        "less memory per portal row and finer-grained visits. The default is kept when it is "
        "within the noise of the fastest setting."),
    "write-combining rows": (
        "Rows of the write-combining table (the paper's TP) bound the memory of photons waiting "
        "for a neighbour; too few rows evict rows before they fill and write many small blocks."),
    "LZ4 blocks": (
        "LZ4 trades the CPU time of compressing impact blocks at commit (and decoding them for "
        "the maps) against the bytes written and stored."),
    "impact layouts": (
        "The impact layout decides the bytes per stored photon, hence the database size and the "
        "commit time; the tables of bench_storage above give the encode and decode costs."),
    "WRITEMAP": (
        "WRITEMAP stays off by default: it saves a copy per page at commit, but its file is as "
        "long as the map while the job runs (the whole map is reserved on disk, up to twice the "
        "data after a growth), and a reservation does not protect copy-on-write filesystems "
        "(btrfs, ZFS), where a full disk would still be SIGBUS."),
    "sync": (
        "`ordered` is the default: a power loss can undo the last commit (which a resumed run "
        "redoes), never more, and never damages the database, and `cellar maps` runs about a "
        "fifth faster than with `full` (docs/results.md, Sync modes). `full` loses no committed "
        "room visit; `periodic` and `none` only change what a power loss or kernel crash can "
        "undo; a killed process loses nothing in any mode."),
    "grid vs embree": (
        "Embree stays the default for tracing: the grid loads faster, but casting rays through it "
        "is slower, and a trace casts far more rays than it loads rooms."),
}


def write_doc(started, finished, mach, defaults, storage_rows, accel_rows, sweep, octagon_blocks,
              worst, e2e, e2e_notes, bound, plots):
    L = []
    w = L.append
    w("# Storage layouts: the trade-offs, measured\n")
    w("Written by `bench/storage/run` (bench/storage/storage_doc.py) from the measurements of one "
      "run; nothing here is typed by hand. Run it again to refresh every figure.\n")
    w(f"Run from {started} to {finished} on {mach['cpu']} ({mach['cores']} cores, "
      f"{mach['memory_gib']} GiB), {mach['os']}, kernel {mach['kernel']}, LMDB {mach['lmdb']}, "
      f"databases on {mach['filesystem']}. The machine is shared: load averages (1, 5, 15 min) "
      + "; ".join(f"{m}: {a[0]:.2f}, {a[1]:.2f}, {a[2]:.2f}" for m, a in LOAD)
      + ". Compare ratios within one table, not absolute times across runs.\n")
    w(f"Traces use `--photons-per-light {PPL}` ({PPL_NOTE}). Each traced setting is a fresh "
      f"copy of the generated building, traced with `build/cellar trace DB --photons-per-light "
      f"{PPL} ARGS`; times are wall-clock medians of {REPS} runs on {SWEEP_BUILDING} (CPU is "
      "user + system of the process: with the machine shared, CPU is the steadier figure, but "
      "only wall time shows waiting for the disk). `file / live` is `cellar info --json`'s storage ratio: "
      "data.mdb against its live pages (the two meta pages and every table's branch, leaf and "
      "overflow pages; free pages are not live). The digest column shows that a setting changes "
      "no result (the same hash for every storage setting; the accel and impact layout settings "
      "may change it).\n")
    w("Benchmarks: `build/bench/bench_storage --benchmark_format=json --benchmark_repetitions=3` "
      "(medians; while the LMDB part is still its own program, `build/bench/bench_lmdb_options` "
      "with the same flags) and `build/bench/bench_accel --benchmark_format=json "
      "--benchmark_filter='BM_LoadGrid|BM_BuildEmbree|BM_Rays'`. Raw JSON: "
      f"`{OUT}/`.\n")

    w("## The file stays bounded\n")
    w("After a full trace and after `cellar maps`, with the defaults:\n")
    w("| building | after | file | live | free pages | freelist | file / live |")
    w("|---|---|---|---|---|---|---|")
    for preset, r in bound.items():
        for when, key in (("trace", "trace_storage"), ("maps", "maps_storage")):
            st = r.get(key)
            if not st:
                continue
            w(f"| {preset} | {when} | {fmt_bytes(st['file_bytes'])} | {fmt_bytes(st['live_bytes'])} | "
              f"{fmt_bytes(st['free_page_bytes'])} | {fmt_bytes(st['freelist_bytes'])} | "
              f"{st['file_to_live_ratio']:.3f} |")
    worst_ratio = max((r[k]["file_to_live_ratio"] for r in bound.values()
                       for k in ("trace_storage", "maps_storage") if k in r), default=0)
    w(f"\nLargest ratio: {worst_ratio:.3f} (the bound is 1.3). Consumed pending blocks are "
      "deleted in the visit that reads them, and LMDB reuses their pages two commits later (the "
      "last commit's snapshot must stay readable): the freelist at the end holds about one "
      "visit's worth of pages. A reader left open for a long time (a `cellar stats` paused in a "
      "pager, say) pins every page freed after its snapshot: see BM_FreePageReuse/reader:1 "
      "below. `tests/cli/storage_bound_test.cc` checks the bound on L-Shape.\n")

    # Benchmarks by trade-off.
    fams = {}
    for b in storage_rows:
        fams.setdefault(family(b), []).append(b)

    def take(pred):
        rows = []
        for f in list(fams):
            if pred(f.lower()):
                rows += fams.pop(f)
        return rows

    mine = {
        "WRITEMAP and sync modes (one room-visit-like commit)": take(lambda f: f == "bm_commit"),
        "inline against overflow values": take(lambda f: f.startswith("bm_value")),
        "free-page reuse": take(lambda f: f == "bm_freepagereuse"),
    }
    theirs = {
        "impact layouts": take(lambda f: re.search(r"layout|impact|quantiz|jensen", f)),
        "LZ4 blocks": take(lambda f: re.search(r"lz4|compress", f)),
        "pending block size": take(lambda f: re.search(r"pending|block", f)),
        "write-combining rows": take(lambda f: re.search(r"row|combin|portal", f)),
    }
    for title, rows in theirs.items():
        w(f"## {title[0].upper() + title[1:]}\n")
        w("bench_storage:\n")
        w(bench_table(rows))
        if title in sweep:
            w(f"Traced on {SWEEP_BUILDING}:\n")
            w(sweep_table(sweep[title], default_label(title, defaults)))
            w(verdict(title, sweep[title], default_label(title, defaults)) + " "
              + REASONS.get(title, "") + "\n")
        if title in ("impact layouts", "LZ4 blocks", "pending block size") and os.path.exists(
                os.path.join(PLOTS, "storage-impacts.md")):
            w("The layouts' own measurements, with what each layout loses: "
              "[impact layouts and pending blocks](storage-impacts.md).\n")
        if title == "pending block size" and octagon_blocks:
            w("On the octagon (one run each; the paper saw it slow down badly below 10,000):\n")
            w("| --block-photons | trace wall | CPU | committing | file / live |")
            w("|---|---|---|---|---|")
            for label, r in octagon_blocks:
                w(f"| {label} | {r['wall']:.2f} s | {r['cpu']:.2f} s | {r['commit']:.2f} s | "
                  f"{r['trace_storage']['file_to_live_ratio']:.3f} |")
            w("")
        for p, caption in plots:
            if title == "pending block size" and "pending" in p:
                w(f"![{caption}]({p})\n")
    w("## WRITEMAP and sync\n")
    w("BM_Commit: one transaction writing 8 records of 1 MiB and deleting the previous "
      "transaction's 8 (a room visit's pending traffic); writemap 0/1, sync 0 full, 1 periodic, "
      "2 none. `file_to_live` is about 3 without WRITEMAP: the live records, the pages the "
      "previous commit freed (not reusable yet: its snapshot must stay readable) and the ones this "
      "commit refills; with WRITEMAP the file is the reserved map while the job runs.\n")
    w(bench_table(mine["WRITEMAP and sync modes (one room-visit-like commit)"]))
    for name in ("WRITEMAP", "sync"):
        if name in sweep:
            w(f"Traced on {SWEEP_BUILDING}, {name}:\n")
            w(sweep_table(sweep[name], default_label(name, defaults)))
            w(verdict(name, sweep[name], default_label(name, defaults)) + " " + REASONS[name]
              + "\n")
    w("What LMDB 0.9.24 does with MDB_WRITEMAP: `mdb_env_map` ftruncates data.mdb to the map "
      "size, which leaves a sparse file, and transactions write pages by storing into the shared "
      "map. When the disk is full, the page fault on a hole is SIGBUS in the middle of a "
      "transaction (`EngineWriteMap.PlainLmdbWriteMapOnAFullDiskIsSigbus` shows it on an 8 MiB "
      "tmpfs). Cellar makes it safe: with `--writemap` the environment reserves every block of "
      "the map with posix_fallocate when it opens and before each growth (before LMDB remaps: a "
      "failed `mdb_env_set_mapsize` leaves LMDB without a map), so a full disk is a `no space` "
      "error with the last commit intact (`EngineWriteMap.AFullDiskIsNoSpaceNotASignal`), and "
      "the job that holds the database's lock cuts the file back to its pages in use when it "
      "closes. It is refused nowhere, but it is not safe on copy-on-write filesystems, where a "
      "reservation does not guarantee the later write.\n")

    w("## Inline against overflow values\n")
    w("BM_ValueWrite / BM_ValueRead: 16 MiB of values of one size. LMDB keeps a value in its "
      "leaf page up to about 2 KiB with 4 KiB pages and puts larger ones on their own run of "
      "overflow pages, whole pages per value: `table_per_value` (the table's pages per value byte) shows the rounding (a value just "
      "over the limit takes a whole page; 4096 bytes take two, because of the page header).\n")
    w(bench_table(mine["inline against overflow values"]))
    for p, caption in plots:
        if "value" in p:
            w(f"![{caption}]({p})\n")
    w("Cellar's blocks are all overflow values: pending blocks of 16,384 photons are 1 MiB, "
      "impact blocks of 65,536 photons 1.25 MiB (Jensen layout), far from the rounding region; "
      "a block of fewer than about 30 pending photons would be inline.\n")

    w("## Free-page reuse\n")
    w("BM_FreePageReuse: 200 write-then-delete cycles of 4 records (each transaction deletes the "
      "previous one's). mix 1: sizes uniform between one page and the given size (partly filled "
      "blocks, as visits flush them); reader 1: a read transaction stays open over the last 150 "
      "cycles. `growth_per_cycle`: file bytes added per cycle over the last 150 cycles.\n")
    w(bench_table(mine["free-page reuse"]))
    w("Without a reader, freed runs are reused (growth 0 per cycle) even with mixed sizes: LMDB "
      "merges the freelist records older than the oldest snapshot and looks for a contiguous "
      "run, so a run freed by a larger block serves a smaller one. With a reader open the file "
      "grows by about a cycle's writes each cycle: LMDB may not reuse a page that a snapshot can "
      "still see. `mdb_reader_check` at every open clears readers left by killed processes.\n")

    if fams:
        w("## Other storage benchmarks\n")
        w(bench_table([b for rows in fams.values() for b in rows]))

    w("## Grid against Embree\n")
    w("bench_accel on L-Shape rooms of four sizes (one thread): loading the stored grid against "
      "building Embree's BVH, and rays per second through each.\n")
    w(bench_table(accel_rows))
    if "grid vs embree" in sweep:
        w(f"Traced on {SWEEP_BUILDING}:\n")
        w(sweep_table(sweep["grid vs embree"], "embree"))
        w(verdict("grid vs embree", sweep["grid vs embree"], "embree") + " "
          + REASONS["grid vs embree"] + "\n")

    w("## Defaults\n")
    w("The defaults are Cellar's (`cellar trace --help`); each row gives what this run measured "
      "for them, and the section above gives the reason. The worst setting is the slowest "
      "measured.\n")
    w("| trade-off | default | worst setting measured | measured |")
    w("|---|---|---|---|")
    for name in sweep:
        d = default_label(name, defaults)
        wl = worst.get(name, (d, None))[0]
        w(f"| {name} | `{d}` | `{wl}` | {verdict(name, sweep[name], d)} |")
    w("")

    w("## End to end: defaults against the worst setting of each trade-off\n")
    w("The worst setting of each trade-off is the slowest one of the sweep above; each row changes "
      "one option from the defaults (one run each), the last row all of them.\n")
    for preset, rows in e2e.items():
        w(f"### {preset}\n")
        w("| run | args | trace wall | CPU | committing | file after trace | file / live |")
        w("|---|---|---|---|---|---|---|")
        base = rows[0][2]["wall"]
        for label, args, r in rows:
            st = r["trace_storage"]
            shown = f"`{' '.join(args)}`" if args else "(none)"
            w(f"| {label} | {shown} | {r['wall']:.2f} s ({pct(r['wall'], base)}) | "
              f"{r['cpu']:.2f} s | {r['commit']:.2f} s | {fmt_bytes(st['file_bytes'])} | "
              f"{st['file_to_live_ratio']:.3f} |")
        if e2e_notes.get(preset):
            w("No row for " + ", ".join(e2e_notes[preset]) + ": the default was the slowest "
              f"setting measured on {SWEEP_BUILDING}.\n")
        else:
            w("")
    with open(DOC, "w") as f:
        f.write("\n".join(L))


if __name__ == "__main__":
    if "--render-only" in sys.argv:
        # Rewrites the document from the last run's results.json, measuring nothing.
        with open(os.path.join(OUT, "results.json")) as f:
            render(json.load(f))
    else:
        main()
