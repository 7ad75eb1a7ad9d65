#!/usr/bin/env bash
# The code gates of the test command (scripts/test.sh): formatting, clippy with every warning an
# error (missing_docs included: every crate warns on undocumented public items), and rustdoc with
# every warning an error (broken intra-doc links). One release profile, as everything else.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo fmt --all --check
# Every integration-test file is compiled: each crate's tests/ and tests/e2e/ are one binary
# whose main.rs declares its files (`autotests = false`), so a file that no main.rs declares
# (`mod NAME;`) and no [[test]] names would be silently skipped.
unlisted=()
for f in crates/*/tests/*.rs tests/e2e/*.rs; do
  dir=$(dirname "$f"); name=$(basename "$f" .rs)
  [[ "$name" == main ]] && continue
  grep -qx "mod $name;" "$dir/main.rs" 2>/dev/null && continue
  grep -qs "path = \"tests/$name.rs\"" "$(dirname "$dir")/Cargo.toml" && continue
  unlisted+=("$f")
done
if [[ ${#unlisted[@]} -gt 0 ]]; then
  echo "gates: test files that no tests/main.rs declares and no [[test]] names, so they never run: ${unlisted[*]}" >&2
  exit 1
fi
cargo clippy --release --workspace --all-targets --locked -- -D warnings
RUSTDOCFLAGS="-D warnings" cargo doc --release --workspace --no-deps --locked --quiet
echo "gates: every test file declared; fmt, clippy and rustdoc clean"
