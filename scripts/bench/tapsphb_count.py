#!/usr/bin/env python3
"""Instrument a built copy of the thesis's tapping program for scripts/bench_tapping.sh.

    tapsphb_count.py IN.cpp OUT.cpp

IN.cpp is the tapsphb.cpp that ../shared/peers/tapsphb/build.sh writes in its output directory
(a temporary directory of the benchmark; nothing of the program is kept in the project). OUT.cpp
is the same program with two additions and nothing else changed:

* the seed of its generator is read from the environment variable TAPSPHB_SEED when it is set
  (the printed program seeds from the clock, so runs started in the same second would repeat);
* collisions are counted by kind, per settle (pouring = settle 0, tap k = settle k), and one line
  per settle is appended to colkinds.txt (flushed) just before the settle's block of finals.txt is
  written: all collisions; disk-disk with both disks moving; disk-disk with one disk stopped
  (the program's "reflection"); floor; side walls; zero-time collisions (less than 1e-12
  of simulated time after the previous one: pairs resting in contact); collisions of a disk lifted earlier in the settle; and the
  collisions in the last 10 % of the settle's simulated time. The counters cost a few integer
  increments and one store per collision.

Every insertion is anchored on an exact line that must occur exactly once (assert), so a different
build fails loudly instead of counting the wrong thing.
"""
import sys

src_path, dst_path = sys.argv[1], sys.argv[2]
lines = open(src_path).read().split("\n")

COUNTERS = r"""
/* --- benchmark instrumentation (scripts/bench/tapsphb_count.py) --- */
static long bc_all, bc_mm, bc_ms, bc_floor, bc_wall, bc_zero, bc_lifted;
static double *bc_times = 0, bc_prev = 0.0; static long bc_cap = 0;
static char *bc_liftflag = 0;
static void bc_reset(int n) {
    bc_all = bc_mm = bc_ms = bc_floor = bc_wall = bc_zero = bc_lifted = 0;
    bc_prev = 0.0;
    if (!bc_liftflag) bc_liftflag = (char *) calloc(n + 3, 1);
    memset(bc_liftflag, 0, n + 3);
}
static void bc_lift(int k) { if (bc_liftflag) bc_liftflag[k] = 1; }
"""

COUNT_ONE = r"""{ /* benchmark instrumentation */
int a_ = hit, b_ = hitpartn;
if (bc_all >= bc_cap) { bc_cap = bc_cap ? 2 * bc_cap : 1 << 20;
  bc_times = (double *) realloc(bc_times, bc_cap * sizeof(double)); }
bc_times[bc_all++] = elapsedtime;
if (elapsedtime - bc_prev < 1e-12) bc_zero++;
bc_prev = elapsedtime;
if (a_ >= numtot) { int t_ = a_; a_ = b_; b_ = t_; }
if (b_ == numtot + 1) bc_floor++;
else if (b_ >= numtot) bc_wall++;
else if (powder[a_].stopped || powder[b_].stopped) bc_ms++;
else bc_mm++;
if ((a_ < numtot && bc_liftflag[a_]) || (b_ < numtot && bc_liftflag[b_])) bc_lifted++;
}"""

WRITE = r"""{ /* benchmark instrumentation */
long late_ = 0, k_;
for (k_ = 0; k_ < bc_all; k_++) if (bc_times[k_] > 0.9 * elapsedtime) late_++;
FILE *bcf = fopen("colkinds.txt", "a");
fprintf(bcf, "settle=%d collisions=%ld disk_moving_moving=%ld disk_moving_stopped=%ld floor=%ld "
        "wall=%ld zero_time=%ld lifted_disk=%ld last_10pct=%ld sim_time=%.6g cpu_clock_s=%.3f\n",
        tapcnt, bc_all, bc_mm, bc_ms, bc_floor, bc_wall, bc_zero, bc_lifted, late_, elapsedtime,
        (double) clock() / CLOCKS_PER_SEC);
fclose(bcf);
}"""


def find(exact):
    hits = [i for i, l in enumerate(lines) if l.strip() == exact]
    assert len(hits) == 1, (exact, hits)
    return hits[0]


# Counters after the global collision counter.
i = find("int tottap = 0;")
lines[i + 1:i + 1] = COUNTERS.split("\n")
# Seed from the environment.
i = find("srand(s);")
lines[i] = 'if (getenv("TAPSPHB_SEED")) s = (unsigned) atol(getenv("TAPSPHB_SEED"));\nsrand(s);'
# Mark a disk lifted (liftv is the vertical lift; lifth lifts through it or moves sideways).
i = find("void liftv(int nfirst, double maxlift, bool pumpenergy = false)")
assert lines[i + 1].strip() == "{"
lines[i + 1] = "{ bc_lift(nfirst);"
i = find("void lifth(int nfirst, int nsecond, double factor = 0.1)")
assert lines[i + 1].strip() == "{"
lines[i + 1] = "{ bc_lift(nfirst); bc_lift(nsecond);"
# Count each collision of the main loop before it is done (stopped flags as the program sees them).
i = find("docollision(hit, hitpartn);")
lines[i] = COUNT_ONE + "\n" + lines[i]
# Reset per settle, write per settle.
i = find("run(ncol);")
assert lines[i - 1].strip() == "initcoltimes();"
lines[i] = "bc_reset(numtot);\nrun(ncol);\n" + WRITE
open(dst_path, "w").write("\n".join(lines))
