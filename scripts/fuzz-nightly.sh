#!/usr/bin/env bash
# Nightly fuzzing (docs/reliability.md): every target of scripts/test-fuzz.sh for a fixed time
# (default 20 min each, JR_FUZZ_SECONDS to change) from a seed that changes every night (the
# date; JR_FUZZ_SEED to replay one). Findings are left in build-fuzz/findings/<target>/.
# Usage: scripts/fuzz-nightly.sh [target...]
set -euo pipefail
cd "$(dirname "$0")/.."
export JR_FUZZ_SECONDS=${JR_FUZZ_SECONDS:-1200}
export JR_FUZZ_SEED=${JR_FUZZ_SEED:-$(date +%Y%m%d)}
echo "fuzz-nightly: seed $JR_FUZZ_SEED, $JR_FUZZ_SECONDS s per target" >&2
exec bash scripts/test-fuzz.sh "$@"
