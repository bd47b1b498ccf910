#!/usr/bin/python3
"""What the ranks of an MPI run send and receive per step (bench/README.md, "Many processes").

Runs granite_bench under `mpirun -n P` (oversubscribed where P exceeds the cores: the traffic does
not depend on the speed) for each P and N, and prints per rank and step the bytes sent and
received and the messages sent: in all, in the halos of the list rebuilds and inner-list updates,
and in the shares of the whole state (engine/distribution.hpp). Then it fits the step's own
exchange (ghosts, export slots, block totals) and a halo's bytes to c n^(2/3), n = N / P spheres
per rank (a subdomain's surface), and projects them to P ranks of n spheres each on a cluster,
with a measuring step's contact counts of the ghosts (every --measure-every steps) and a re-sort
(every --sort-every steps: the whole state's share and the curve's order over every particle, on
every rank); and fits rank 0's memory at the largest N to replicated + own / P bytes a sphere,
projected the same way.

usage: bench/mpi_traffic.py [--build build] [--benchmark B1] [--particles 32000,256000] [--rebuild-every 50]
                            [--ranks 2,4,8] [--steps 300] [--project 100000000:1024] [--measure-every 100]
                            [--sort-every 1000] [--sort-seconds 6e-8]
"""
import argparse
import json
import math
import os
import pathlib
import shutil
import statistics
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]


def run(exe, bench, n, ranks, steps, rebuild_every):
    env = dict(os.environ, OMP_NUM_THREADS="1", OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
    cmd = ["mpirun", "-n", str(ranks), "--oversubscribe", "--bind-to", "none", str(exe), bench, "-n", str(n),
           "--steps", str(steps), "--threads", "1", "--rebuild-every", str(rebuild_every), "--json"]
    done = subprocess.run(cmd, capture_output=True, text=True, env=env)
    if done.returncode != 0:
        sys.exit(f"mpi_traffic: {' '.join(cmd)} failed: {done.stderr[-2000:]}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--build", default="build")
    ap.add_argument("--benchmark", default="B1", choices=["B1", "B2"])
    ap.add_argument("--particles", default="32000,256000")
    ap.add_argument("--ranks", default="2,4,8")
    ap.add_argument("--steps", type=int, default=300)
    ap.add_argument("--rebuild-every", type=int, default=50,
                    help="steps between list rebuilds, each a halo's refresh (the engine aims at an inner-list "
                         "update, a refresh of the listed pairs' positions, every 50 steps)")
    ap.add_argument("--measure-every", type=int, default=100,
                    help="steps between measuring steps in the projection, each sending the ghosts' contact counts")
    ap.add_argument("--sort-every", type=int, default=1000, help="steps between re-sorts (the engine's interval)")
    ap.add_argument("--sort-seconds", type=float, default=6e-8,
                    help="s a sphere of the whole run that a re-sort costs every rank (the curve's order over all "
                         "of them and the permutation of the records): 31-39 ns measured at 32,000 and 256,000 "
                         "spheres (granite_bench --sort-every 1 against 0, one process: bench/README.md), scaled "
                         "by log2 N to 10^8")
    ap.add_argument("--project", default="100000000:1024", help="N:P of the projection")
    ap.add_argument("--rate", type=float, default=3.0e6, help="particle-steps/s of one core (this machine's B1)")
    ap.add_argument("--bandwidth", type=float, default=12.5e9, help="bytes/s a rank receives at (100 Gb/s)")
    ap.add_argument("--latency", type=float, default=2e-6, help="s per message")
    a = ap.parse_args()
    if not shutil.which("mpirun"):
        sys.exit("mpi_traffic: no mpirun (scripts/install-deps.sh installs Open MPI)")
    build = pathlib.Path(a.build)
    exe = (build if build.is_absolute() else ROOT / build) / "bench" / "granite_bench"
    rows = []
    print(f"{a.benchmark}, {a.steps} steps, lists rebuilt every {a.rebuild_every}; per rank and step (mean over the ranks, [largest]):")
    print("    N      P   N/P     exchange sent  exchange received  messages  halos  halo received  whole-state shares")
    for n in map(int, a.particles.split(",")):
        for p in map(int, a.ranks.split(",")):
            j = run(exe, a.benchmark, n, p, a.steps, a.rebuild_every)
            c = j["communication"]
            def own(key):  # the step's own exchange: all but the halos and the shares
                parts = zip(c["per_step"][key], c["in_whole_state_shares_per_step"][key], c["in_halo_refreshes_per_step"][key])
                return [t - s - h for t, s, h in parts]
            sent, got, messages = own("bytes"), own("received"), own("messages")
            halos = c["halo_refreshes"]
            n_real = j["particles"]
            row = {"N": n_real, "P": p, "n": n_real / p, "sent": statistics.mean(sent), "sent_max": max(sent),
                   "received": statistics.mean(got), "messages": statistics.mean(messages), "shares": c["whole_state_shares"],
                   "halos": halos, "steps": a.steps, "memory": j["bytes_per_particle_increase"],
                   "halo_received": statistics.mean(c["in_halo_refreshes_per_step"]["received"]) * a.steps / max(halos, 1)}
            rows.append(row)
            print(f"{n_real:7d} {p:4d} {n_real // p:7d}  {row['sent']:9.0f} [{row['sent_max']:7.0f}]  {row['received']:9.0f}"
                  f"        {row['messages']:6.2f}  {halos:5d}  {row['halo_received']:11.0f}   {row['shares']:6d}")
    # The exchange, per rank: its subdomain's surface. With 2 and 4 ranks the Morton curve's first
    # cuts make slabs through the whole periodic cell (two full cross-sections each, whatever P);
    # from 8 on (a power of 8: cubes) a rank's share is a compact piece, whose surface goes as
    # n^(2/3), n = N / P. The constant is taken there; the gathers of the block totals add
    # gather_bytes a block on every rank whatever P.
    gather_bytes = 3 * 8 + 2 * 72 + 1 + 24 + 64  # a block's fixed totals and its motion totals
    cubes = [r for r in rows if r["P"] in (8, 64, 512)]
    if not cubes:
        sys.exit("mpi_traffic: the fit needs a run on 8 ranks (--ranks ...,8)")
    c = statistics.mean(r["received"] / r["n"] ** (2.0 / 3.0) for r in cubes)
    spread = max(abs(r["received"] / r["n"] ** (2.0 / 3.0) / c - 1.0) for r in cubes)
    msgs = max(r["messages"] for r in cubes)
    print(f"\nexchange received per step and rank, compact subdomains (8 ranks): {c:.0f} (N/P)^(2/3) bytes "
          f"(within {100 * spread:.0f}% of every such run); {msgs:.1f} messages")
    with_halos = [r for r in cubes if r["halos"]]
    if not with_halos:
        sys.exit("mpi_traffic: the halo's fit needs rebuilds in the timed loop (--rebuild-every)")
    h = statistics.mean(r["halo_received"] / r["n"] ** (2.0 / 3.0) for r in with_halos)
    h_spread = max(abs(r["halo_received"] / r["n"] ** (2.0 / 3.0) / h - 1.0) for r in with_halos)
    halo_rate = statistics.mean(r["halos"] / r["steps"] for r in with_halos)
    print(f"a halo received per rank, compact subdomains: {h:.0f} (N/P)^(2/3) bytes (within {100 * h_spread:.0f}%); "
          f"{halo_rate:.4f} a step")
    # A measuring step sends each rank's count of its pairs' contacts on each of its ghosts to the
    # ghost's rank (2 bytes a ghost, to the same neighbours as the exchange; engine/measuring.cpp):
    # at most 2 / 72 of the exchange's bytes, a ghost's motion being 72 bytes of them. Its other
    # sums are the blocks'.
    count_share = 2.0 / 72.0
    big_n, big_p = map(int, a.project.split(":"))
    n_rank = big_n / big_p
    blocks = max(64, big_n // 32768) // 4 * 4  # engine.cpp, make_blocks
    compute = n_rank / a.rate
    exchange_bytes = c * n_rank ** (2.0 / 3.0) + gather_bytes * blocks
    # Messages: up to 26 neighbours of a compact piece, each both ways, and the two gathers, whose
    # latency grows as log2(P) (a recursive doubling).
    messages = max(msgs, 2 * 26) + 2 * math.log2(big_p)
    exchange = exchange_bytes / a.bandwidth + messages * a.latency
    # A halo: the boxes' gather (48 bytes a block), two all-to-alls of sizes and two rounds of
    # messages to the neighbours.
    halo_bytes = h * n_rank ** (2.0 / 3.0) + 48 * blocks
    halo = halo_rate * (halo_bytes / a.bandwidth + (2 * 2 * 26 + 3 * math.log2(big_p)) * a.latency)
    counts_bytes = count_share * c * n_rank ** (2.0 / 3.0)
    shares = (counts_bytes / a.bandwidth + 2 * 26 * a.latency) / a.measure_every
    # A re-sort shares the whole state (engine/state_shares.cpp: a record of 96 bytes, a load of 48
    # and a displacement of 24 for every particle of the other ranks, gathered by recursive
    # doubling) and orders every particle on every rank: both O(N) a rank.
    sort_bytes = 168.0 * (big_n - n_rank)
    resort = (sort_bytes / a.bandwidth + 3 * math.log2(big_p) * a.latency + a.sort_seconds * big_n) / a.sort_every
    print(f"projection, N = {big_n:.3g} on P = {big_p} ({n_rank:.0f} spheres and {blocks // big_p} blocks a rank), "
          f"{a.rate:.3g} particle-steps/s a core, {a.bandwidth:.3g} B/s, {a.latency:.1e} s a message, {messages:.0f} messages:")
    print(f"  compute {1e3 * compute:.2f} ms a step; the exchange {exchange_bytes / 1e6:.2f} MB, {1e3 * exchange:.3f} ms "
          f"(efficiency {compute / (compute + exchange):.3f} from it alone); a halo {halo_bytes / 1e6:.2f} MB, "
          f"{1e3 * halo:.3f} ms a step at {halo_rate:.4f} a step (efficiency {compute / (compute + exchange + halo):.3f} "
          f"with them); a measuring step's contact counts {counts_bytes / 1e3:.1f} kB, "
          f"{1e3 * shares:.4f} ms a step at one every {a.measure_every} steps (efficiency "
          f"{compute / (compute + exchange + halo + shares):.3f} with it); a re-sort {sort_bytes / 1e9:.1f} GB received "
          f"and {a.sort_seconds * big_n:.2f} s of ordering on every rank, {1e3 * resort:.2f} ms a step at one every "
          f"{a.sort_every} steps (efficiency {compute / (compute + exchange + halo + shares + resort):.3f} with it)")
    # Rank 0's memory (peak RSS over the run's setup, bytes a sphere of the whole run) at the
    # largest N, fitted to replicated + own / P: every rank holds every particle's record, and
    # its own blocks' contacts (docs/architecture.md, "Many processes").
    largest = [r for r in rows if r["N"] == max(q["N"] for q in rows)]
    if len(largest) >= 2:
        xs, ys = [1.0 / r["P"] for r in largest], [r["memory"] for r in largest]
        mx, my = statistics.mean(xs), statistics.mean(ys)
        own = sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sum((x - mx) ** 2 for x in xs)
        replicated = my - own * mx
        worst = max(abs(replicated + own * x - y) / y for x, y in zip(xs, ys))
        print(f"memory a rank at N = {largest[0]['N']}: {replicated:.0f} + {own:.0f} / P bytes a sphere (within "
              f"{100 * worst:.0f}% of every run); at N = {big_n:.3g} on P = {big_p}: "
              f"{(replicated + own / big_p) * big_n / 1e9:.1f} GB a rank, {replicated * big_n / 1e9:.1f} GB of it the "
              f"replicated records")


if __name__ == "__main__":
    main()
