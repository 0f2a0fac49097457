#!/usr/bin/env python3
"""Minimise the committed fuzz corpora to the inputs that add edge coverage.

For each target: build it (`cargo fuzz build --sanitizer none`), let libFuzzer record every
input's edges (`-merge=1 -set_cover_merge=1 -use_counters=0 -merge_control_file=...`) over
`corpus/<target>` and the git-ignored `corpus-local/<target>`, then pick greedily:

1. every named input (`crash-*`, `timeout-*`, anything not named by its SHA-1): regressions;
2. inputs until every reached edge of hand-written project code is covered (edges with a frame
   of their inlining chain in this repository, outside serde deserialization code and
   hash-table probes, which vary with hash order);
3. then inputs in order of new edges (any code), while each adds at least --min-gain.

Hit counts and stack depth are not kept (libFuzzer's `ft:` falls more than `cov:`);
serde-derived and dependency edges reached by one short input each are left for the fuzzer
to find again. `corpus/<target>` is rewritten; commit with `git add -A <dir>`.

Needs readelf and llvm-symbolizer (PC table to source files). Run from anywhere:
    python3 orchestrator/fuzz/minimize.py [--min-gain 6] [--dry-run] [target ...]
"""

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
EXTREMES = ["-max_len=3000"]  # the dict changes nothing when only replaying
TARGETS = {
    "fmi_calls": ("fmus/export/fuzz", []),
    "model_description": ("orchestrator/fuzz", []),
    "ssp": ("orchestrator/fuzz", []),
    "scenario": ("orchestrator/fuzz", []),
    "reduce_csv": ("orchestrator/fuzz", EXTREMES),
    "seafloor_csv": ("orchestrator/fuzz", EXTREMES),
    "scenario_extremes": ("orchestrator/fuzz", EXTREMES),
}
SHA1 = re.compile(r"[0-9a-f]{40}")
GENERATED = re.compile(r"serde.*(Deserialize|Visitor|__Field)")


def binary(crate, target):
    return ROOT / crate / "target/x86_64-unknown-linux-gnu/release" / target


def section(binpath, name):
    """(virtual address, size) of an ELF section."""
    out = subprocess.run(["readelf", "-SW", str(binpath)], capture_output=True, text=True,
                         check=True).stdout
    m = re.search(re.escape(name) + r"\s+PROGBITS\s+([0-9a-f]+)\s+[0-9a-f]+\s+([0-9a-f]+)", out)
    if not m:
        sys.exit(f"{binpath}: no {name} section (not built by cargo fuzz?)")
    return int(m.group(1), 16), int(m.group(2), 16)


def hand_written_edges(binpath):
    """Indices of PC-table entries in hand-written project code. The table is filled by
    R_X86_64_RELATIVE relocations in a PIE binary; their addends are the PCs."""
    start, size = section(binpath, "__sancov_pcs")
    pcs = [0] * (size // 16)
    rel = subprocess.run(["readelf", "-rW", str(binpath)], capture_output=True, text=True,
                         check=True).stdout
    for line in rel.splitlines():
        f = line.split()
        if len(f) >= 4 and f[2] == "R_X86_64_RELATIVE":
            off = int(f[0], 16)
            if start <= off < start + size and (off - start) % 16 == 0:
                pcs[(off - start) // 16] = int(f[3], 16)
    sym = subprocess.run(["llvm-symbolizer", f"--obj={binpath}", "--functions=linkage",
                          "--demangle"], input="\n".join(hex(p) for p in pcs),
                         capture_output=True, text=True, check=True).stdout
    blocks = sym.strip("\n").split("\n\n")
    if len(blocks) != len(pcs):
        sys.exit(f"{binpath}: {len(blocks)} symbolized of {len(pcs)} PCs")
    hand = set()
    for i, b in enumerate(blocks):
        lines = b.split("\n")
        funcs, files = lines[0::2], lines[1::2]
        # Code inlined into ours counts, except hash-table probes: they vary with hash order.
        ours = any(f.startswith(str(ROOT) + "/") for f in files)
        probe = any("/hashbrown-" in f for f in files)
        if ours and not probe and not any(GENERATED.search(fn) for fn in funcs):
            hand.add(i)
    return hand


def counter_regions(binpath):
    """libFuzzer splits the 8-bit counters at page boundaries and numbers features from
    8 x (offset of the region): (offset, length) of each region."""
    start, size = section(binpath, "__sancov_cntrs")
    regions, off = [], 0
    head = (-start) % 4096
    if head or size < 4096:
        off = min(size, head) if head else size
        regions.append((0, off))
    while off < size:
        n = min(4096, size - off)
        regions.append((off, n))
        off += n
    return regions


def edge_of(feature, regions):
    for off, n in regions:
        if 8 * off <= feature < 8 * off + n:
            return off + feature - 8 * off
    return None  # stack depth and other non-edge features


def record_edges(crate, target, opts, dirs):
    """{input path: set of edge indices}, from one libFuzzer merge over dirs."""
    regions = counter_regions(binary(crate, target))
    with tempfile.TemporaryDirectory() as tmp:
        ctl, out = Path(tmp, "control"), Path(tmp, "out")
        out.mkdir()
        cmd = [str(binary(crate, target)), "-merge=1", "-set_cover_merge=1", "-use_counters=0",
               f"-merge_control_file={ctl}", *opts, str(out), *map(str, dirs)]
        run = subprocess.run(cmd, capture_output=True, text=True)
        if run.returncode != 0:
            sys.exit(f"{target}: merge failed\n{run.stderr[-2000:]}")
        lines = ctl.read_text().split("\n")
    n = int(lines[0])
    paths = lines[2:2 + n]
    edges = {}
    for line in lines[2 + n:]:
        if line.startswith("FT "):
            f = line.split()
            found = (edge_of(int(x), regions) for x in f[2:])
            edges[paths[int(f[1])]] = {e for e in found if e is not None}
    return edges


def select(edges, hand, min_gain):
    """Named inputs, then greedy on hand-written edges, then greedy while gain >= min_gain."""
    by_name = {}
    for p in sorted(edges):  # one path per file name (corpus-local may repeat corpus)
        by_name.setdefault(os.path.basename(p), p)
    keep = [p for n, p in by_name.items() if not SHA1.fullmatch(n)]
    left = {p: edges[p] for n, p in by_name.items() if SHA1.fullmatch(n)}
    covered = set().union(*(edges[p] for p in keep))
    size = {p: os.path.getsize(p) for p in left}
    while left:
        best = max(left, key=lambda p: (len((left[p] - covered) & hand),
                                        len(left[p] - covered), -size[p], p))
        new = left[best] - covered
        if not new & hand and len(new) < min_gain:
            break
        keep.append(best)
        covered |= left.pop(best)
    return keep, covered


def minimize(target, min_gain, dry_run):
    crate, opts = TARGETS[target]
    fuzz = ROOT / crate
    subprocess.run(["cargo", "fuzz", "build", "--sanitizer", "none", target], cwd=fuzz,
                   check=True)
    corpus, local = fuzz / "corpus" / target, fuzz / "corpus-local" / target
    dirs = [d for d in (corpus, local) if d.is_dir()]
    edges = record_edges(crate, target, opts, dirs)
    keep, covered = select(edges, hand_written_edges(binary(crate, target)), min_gain)
    reached = set().union(*edges.values())
    print(f"{target}: {len(edges)} inputs, {len(reached)} edges -> {len(keep)} inputs, "
          f"{len(covered)} edges")
    if dry_run:
        return len(keep)
    with tempfile.TemporaryDirectory(dir=fuzz) as tmp:
        for p in keep:
            shutil.copy(p, tmp)
        shutil.rmtree(corpus)
        shutil.copytree(tmp, corpus)
    return len(keep)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("targets", nargs="*", default=list(TARGETS))
    ap.add_argument("--min-gain", type=int, default=6,
                    help="past the hand-written edges, keep inputs adding this many edges")
    ap.add_argument("--dry-run", action="store_true", help="report, change nothing")
    args = ap.parse_args()
    unknown = set(args.targets) - set(TARGETS)
    if unknown:
        sys.exit(f"unknown targets {sorted(unknown)}; known: {sorted(TARGETS)}")
    total = sum(minimize(t, args.min_gain, args.dry_run) for t in args.targets)
    print(f"total: {total} inputs")


if __name__ == "__main__":
    main()
