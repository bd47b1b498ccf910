#!/usr/bin/env bash
# bench/peers/compare.sh B1|B2 N THREADS [RANKS]: Granite against LIGGGHTS 3.8 (Debian package) on the
# same benchmark, the same particle list and the same physics, run one after the other and
# interleaved (Granite, LIGGGHTS, Granite, LIGGGHTS, ...), so that the load of a shared machine
# falls on both. Prints each run's particle-steps/s and peak RSS per particle, then the medians,
# and as its last line `ratio: X`, the median over the pairs of Granite / LIGGGHTS throughput.
#
# Environment: BUILD_DIR (default build; granite_bench is built there when missing),
# STEPS (default 2000), REPEATS (pairs of runs, default 3), BIND (Open MPI's --bind-to for both
# codes' processes: none by default, core for one process a core).
# THREADS > 1: Granite gets OMP_NUM_THREADS=THREADS (and --threads); LIGGGHTS runs under
# `mpirun -np THREADS` when mpirun exists, else as one process (said in the output).
# RANKS > 1 (default 1): Granite runs under `mpirun -np RANKS` with THREADS threads in each
# rank, LIGGGHTS under `mpirun -np RANKS x THREADS`: the same cores for both.
set -euo pipefail

usage() { echo "usage: $0 B1|B2 N THREADS [RANKS]" >&2; exit 2; }
[ $# -eq 3 ] || [ $# -eq 4 ] || usage
bench=$1 n=$2 threads=$3 ranks=${4:-1}
case $bench in B1|B2) ;; *) usage ;; esac
[[ $n =~ ^[0-9]+$ && $threads =~ ^[0-9]+$ && $threads -ge 1 && $ranks =~ ^[0-9]+$ && $ranks -ge 1 ]] || usage
procs=$((threads * ranks))
steps=${STEPS:-2000}
repeats=${REPEATS:-3}

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
root=$(cd "$here/../.." && pwd)
build=${BUILD_DIR:-build}
[[ $build = /* ]] || build=$root/$build
exe=$build/bench/granite_bench
if [ ! -x "$exe" ]; then
  echo "compare: building granite_bench in $build" >&2
  [ -f "$build/CMakeCache.txt" ] || cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release >&2
  cmake --build "$build" -j1 --target granite_bench >&2
fi

# LIGGGHTS from Debian when missing.
find_liggghts() {
  command -v liggghts 2>/dev/null && return 0
  dpkg -L liggghts 2>/dev/null | grep -E '/bin/(liggghts|lmp_[a-z]+)$' | head -n 1
}
lig=$(find_liggghts || true)
if [ -z "$lig" ]; then
  echo "compare: installing liggghts (apt-get install -y liggghts)" >&2
  sudo_cmd=""
  [ "$(id -u)" -ne 0 ] && sudo_cmd="sudo"
  export DEBIAN_FRONTEND=noninteractive
  $sudo_cmd apt-get install -y liggghts >&2 || { $sudo_cmd apt-get update -qq >&2 && $sudo_cmd apt-get install -y liggghts >&2; }
  lig=$(find_liggghts)
fi
lig_version=$(dpkg-query -W -f='${Version}' liggghts 2>/dev/null || echo unknown)

# `mpirun -np K` with Open MPI's options for this machine (as root, more ranks than cores; unbound,
# or BIND=core: a process to a core, for both codes, where one thread runs in each).
mpi_launch() {
  local -n into=$1
  into=(mpirun -np "$2")
  if mpirun --version 2>&1 | grep -qi "open mpi"; then
    [ "$(id -u)" -eq 0 ] && into+=(--allow-run-as-root)
    into+=(--oversubscribe --bind-to "${BIND:-none}")
  fi
}
# Launchers for LIGGGHTS and, with RANKS > 1, Granite.
launch=()
granite_launch=()
mpi_note="1 process"
if [ "$ranks" -gt 1 ]; then
  command -v mpirun >/dev/null 2>&1 || { echo "compare: RANKS=$ranks needs mpirun (scripts/install-deps.sh installs Open MPI)" >&2; exit 2; }
  mpi_launch granite_launch "$ranks"
fi
if [ "$procs" -gt 1 ]; then
  if command -v mpirun >/dev/null 2>&1; then
    mpi_launch launch "$procs"
    mpi_note="mpirun -np $procs"
  else
    mpi_note="1 process (no mpirun on this machine, THREADS=$threads applies to Granite only)"
  fi
fi

# The shared particle list: Granite's own file (B2: <build>/bench/b2-N.particles, generated
# once) converted to a LIGGGHTS data file.
work=$build/bench/compare-$bench-$n
mkdir -p "$work"
data=$work/$bench-$n.data
"$exe" "$bench" --particles "$n" --write-liggghts "$data" >&2
deck=$here/$(echo "$bench" | tr 'B' 'b').in
timer=()
[ -x /usr/bin/time ] && timer=(/usr/bin/time -v -o "$work/liggghts.time")

echo "compare $bench: $n spheres, $steps steps, THREADS=$threads, RANKS=$ranks; Granite: $exe (OMP_NUM_THREADS=$threads, $ranks rank(s));" \
  "LIGGGHTS $lig_version: $lig, $mpi_note; MPI processes --bind-to ${BIND:-none}; $repeats interleaved pairs; $(nproc) cores, $(date -u +%Y-%m-%dT%H:%MZ)"

# LIGGGHTS' own baseline (binary, libraries, MPI): peak RSS of a 32-sphere B1 run of one step,
# so that its increase per particle can be set beside Granite's.
base_kib=0
if [ ${#timer[@]} -gt 0 ]; then
  "$exe" B1 --particles 32 --write-liggghts "$work/baseline.data" 2>/dev/null
  (cd "$work" && /usr/bin/time -v -o "$work/baseline.time" "${launch[@]}" "$lig" -in "$here/b1.in" \
      -var datafile "$work/baseline.data" -var steps 1 -log none > /dev/null 2>&1) &&
    base_kib=$(sed -n 's/.*Maximum resident set size (kbytes): //p' "$work/baseline.time")
fi

results=$work/results.jsonl
: > "$results"
show_last() {  # the last $1 runs, one line each
  python3 - "$results" "$1" <<'EOF'
import json, sys
for a in [json.loads(l) for l in open(sys.argv[1])][-int(sys.argv[2]):]:
    print(f"  run {a['run']} {a['code']:8s}: {a['particle_steps_per_second']:.4g} particle-steps/s "
          f"({a['seconds']:.3f} s), peak RSS {a.get('bytes_per_particle', float('nan')):.0f} bytes/particle, "
          f"contacts/sphere {a.get('contacts_per_sphere_start', float('nan')):.3f} -> "
          f"{a.get('contacts_per_sphere_end', float('nan')):.3f}, {a.get('rebuilds', '?')} rebuilds, "
          f"kinetic energy {a.get('kinetic_energy_start', float('nan')):.3g} -> {a.get('kinetic_energy_end', float('nan')):.3g} J",
          flush=True)
EOF
}
for r in $(seq 1 "$repeats"); do
  # A: Granite
  OMP_NUM_THREADS=$threads "${granite_launch[@]}" "$exe" "$bench" --particles "$n" --steps "$steps" --threads "$threads" --json > "$work/granite.json"
  python3 - "$work/granite.json" "$r" >> "$results" <<'EOF'
import json, sys
g = json.load(open(sys.argv[1]))
g["run"] = int(sys.argv[2])
ranks = g.get("ranks", 1)
if ranks > 1:  # rank 0's own peak RSS: the total estimated as ranks x rank 0's, as LIGGGHTS' below
    for key in ("bytes_per_particle", "bytes_per_particle_increase"):
        g[key] *= ranks
    g["rss_estimated_from_rank_0"] = True
print(json.dumps(g))
EOF
  # B: LIGGGHTS, in the work directory (it writes log files there)
  rm -f "$work/liggghts.time"
  (cd "$work" && "${timer[@]}" "${launch[@]}" "$lig" -in "$deck" -var datafile "$data" -var steps "$steps" \
      -log "$work/log.liggghts" > "$work/liggghts.out" 2>&1) || {
    echo "compare: LIGGGHTS failed; its output:" >&2; tail -n 30 "$work/liggghts.out" >&2; exit 1; }
  python3 - "$work/liggghts.out" "$work/liggghts.time" "$r" "$threads" "${#launch[@]}" "$base_kib" >> "$results" <<'EOF'
import json, os, re, sys
out, timefile, run, threads, mpi = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4]), int(sys.argv[5]) > 0
base_kib = int(sys.argv[6] or 0)
text = open(out).read()
m = re.search(r"Loop time of ([0-9.eE+-]+) on (\d+) procs? for (\d+) steps with (\d+) atoms", text)
if not m:
    sys.exit("compare: no 'Loop time' line in " + out)
seconds, procs, steps, atoms = float(m.group(1)), int(m.group(2)), int(m.group(3)), int(m.group(4))
res = {"code": "liggghts", "run": run, "seconds": seconds, "procs": procs, "steps": steps, "particles": atoms,
       "particle_steps_per_second": atoms * steps / seconds}
# thermo rows: step atoms ke per_sphere, the last before the loop line
rows = [l.split() for l in text[:m.start()].splitlines()]
rows = [r for r in rows if len(r) == 4 and r[0].isdigit()]
if rows:
    res["contacts_per_sphere_start"] = float(rows[0][3])
    res["contacts_per_sphere_end"] = float(rows[-1][3])
    res["kinetic_energy_start"] = float(rows[0][2])
    res["kinetic_energy_end"] = float(rows[-1][2])
b = re.search(r"Neighbor list builds = (\d+)", text)
if b:
    res["rebuilds"] = int(b.group(1))
if os.path.exists(timefile):
    t = re.search(r"Maximum resident set size \(kbytes\): (\d+)", open(timefile).read())
    if t:
        kib = int(t.group(1))
        # with mpirun, wait4 reports the largest rank: the total is estimated as ranks x largest
        res["rss_peak_kib"] = kib * (procs if mpi else 1)
        res["rss_estimated_from_largest_rank"] = mpi and procs > 1
        res["bytes_per_particle"] = 1024.0 * res["rss_peak_kib"] / atoms
        if base_kib > 0:
            res["rss_before_kib"] = base_kib * (procs if mpi else 1)
            res["bytes_per_particle_increase"] = 1024.0 * (res["rss_peak_kib"] - res["rss_before_kib"]) / atoms
print(json.dumps(res))
EOF
  show_last 2
done

python3 - "$results" <<'EOF'
import json, statistics, sys
rows = [json.loads(l) for l in open(sys.argv[1])]
g = [r for r in rows if r["code"] == "granite"]
l = [r for r in rows if r["code"] == "liggghts"]
if not g or len(g) != len(l):
    sys.exit("compare: incomplete results")
med = lambda xs: statistics.median(xs) if xs else float("nan")
def show(name, rs):
    rate = med([r["particle_steps_per_second"] for r in rs])
    bpp = med([r["bytes_per_particle"] for r in rs if "bytes_per_particle" in r])
    extra = ""
    if "bytes_per_particle_increase" in rs[0]:
        what = "the RSS before setup" if name.strip() == "granite" else "a 32-sphere run"
        extra = f" (increase over {what}: {med([r['bytes_per_particle_increase'] for r in rs]):.0f})"
    c0 = med([r["contacts_per_sphere_start"] for r in rs if "contacts_per_sphere_start" in r])
    c1 = med([r["contacts_per_sphere_end"] for r in rs if "contacts_per_sphere_end" in r])
    print(f"{name}: {rate:.4g} particle-steps/s (median of {len(rs)}), peak RSS {bpp:.0f} bytes/particle{extra}, "
          f"contacts per sphere {c0:.3f} -> {c1:.3f}")
show("granite ", g)
show("liggghts", l)
ratios = [a["particle_steps_per_second"] / b["particle_steps_per_second"] for a, b in zip(g, l)]
print("pair ratios: " + " ".join(f"{x:.3f}" for x in ratios))
print(f"ratio: {statistics.median(ratios):.3f}")
EOF
