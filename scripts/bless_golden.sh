#!/usr/bin/env bash
# Rewrite the golden records of every x86-64 kernel pgrad's digests are kept for, on one machine:
#   tests/golden/x86_64-avx2-fma-avx/  AVX2 and FMA, with or without AVX-512 (this machine, if it is one)
#   tests/golden/x86_64-avx/           AVX without FMA (qemu-x86_64 -cpu SandyBridge)
#   tests/golden/x86_64/               neither (qemu-x86_64 -cpu Nehalem)
# and check the AVX2 records once more on an emulated AVX2 CPU without AVX-512 (EPYC-Milan, Zen 3).
# Only for a commit that says which records change and why. Needs qemu-x86_64 (Debian's qemu-user);
# about a minute after the release build.
set -euo pipefail
cd "$(dirname "$0")/.."
command -v qemu-x86_64 >/dev/null || { echo "qemu-x86_64 not found: apt-get install qemu-user" >&2; exit 1; }
cargo build --release --all-targets
native=$(target/release/pgrad kernel)
if [ "$native" = x86_64-avx2-fma-avx ]; then
  PGRAD_BLESS=1 cargo test --release --test cli golden
else
  PGRAD_BLESS=1 PGRAD_GOLDEN_CPU=Haswell cargo test --release --test cli golden
fi
# A qemu that emulates less than a model would bless another kernel's folder: check first.
for pair in SandyBridge:x86_64-avx Nehalem:x86_64; do
  cpu=${pair%%:*} want=${pair#*:}
  got=$(qemu-x86_64 -cpu "$cpu" target/release/pgrad kernel 2>/dev/null)
  [ "$got" = "$want" ] || { echo "qemu-x86_64 -cpu $cpu runs the kernel ${got:-?}, not $want" >&2; exit 1; }
  PGRAD_BLESS=1 PGRAD_GOLDEN_CPU=$cpu cargo test --release --test cli golden
done
# qemu prints a warning for each CPUID bit it does not emulate; the check is the tests' result.
PGRAD_GOLDEN_CPU=EPYC-Milan cargo test --release --test cli golden 2>&1 | grep -v '^qemu-x86_64: warning' | tail -3
git status --short tests/golden
