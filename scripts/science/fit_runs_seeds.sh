#!/usr/bin/env bash
# The fit-recovery test (tests/tests/fit_runs.rs) for consecutive seeds: runs it once per seed
# with GRANULAR_FIT_SEED, prints every pull (fitted − truth)/(batch standard error) and a
# summary: failures, the largest |pull|, and the pulls' mean and standard deviation, which for
# correct code is Student-t with 15 degrees of freedom (sd √(15/13) = 1.074).
# Usage: scripts/science/fit_runs_seeds.sh [FIRST [COUNT]]   (default seeds 1..20; ≈ 10 s per seed)
set -euo pipefail
cd "$(dirname "$0")/../.."
first="${1:-1}"
count="${2:-20}"
cargo build --release -q --workspace --bins
cargo test --release -q -p granular-e2e --test fit_runs --no-run
out=$(mktemp)
failed=0
for ((s = first; s < first + count; s++)); do
    if ! GRANULAR_FIT_SEED=$s cargo test --release -q -p granular-e2e --test fit_runs -- --nocapture \
        2>&1 | grep -E '^seed ' >>"$out"; then
        echo "seed $s: FAILED"
        failed=$((failed + 1))
    fi
done
cat "$out"
python3 - "$out" "$failed" "$count" <<'PY'
import re, sys, statistics
pulls = [float(m.group(1)) for line in open(sys.argv[1]) if (m := re.search(r"pull (-?[0-9.]+)", line))]
print(f"{sys.argv[3]} seeds, {sys.argv[2]} failed; {len(pulls)} pulls: max |pull| {max(map(abs, pulls)):.2f}, "
      f"mean {statistics.mean(pulls):.3f}, sd {statistics.stdev(pulls):.3f} (t15: 0, 1.074); "
      f"|pull| > 2: {sum(abs(p) > 2 for p in pulls)} (t15 expects {0.064 * len(pulls):.1f})")
PY
rm -f "$out"
exit "$failed"
