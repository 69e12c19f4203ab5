#!/usr/bin/env bash
# scripts/ffi-header.sh - regenerate the C header of crates/diarc-ffi with
# cbindgen and check it against the committed include/diarc.h.
#
#   scripts/ffi-header.sh           # check: fails if the header is stale
#   scripts/ffi-header.sh --write   # regenerate include/diarc.h in place
#
# Installs cbindgen (pinned: CBINDGEN_VERSION) with `cargo install --locked`
# if it is missing or another version (about 1-2 minutes once).
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
CRATE="$ROOT/crates/diarc-ffi"
HEADER="$CRATE/include/diarc.h"
CBINDGEN_VERSION=0.29.4

die() { printf 'ffi-header.sh: %s\n' "$*" >&2; exit 1; }

if ! command -v cbindgen >/dev/null || [ "$(cbindgen --version | awk '{print $2}')" != "$CBINDGEN_VERSION" ]; then
    echo "== cargo install cbindgen --locked --version $CBINDGEN_VERSION"
    cargo install cbindgen --locked --version "$CBINDGEN_VERSION" --quiet
fi

tmp="$(mktemp)"
trap 'rm -f "$tmp"' EXIT
# cbindgen only parses the sources (no build): a few seconds.
(cd "$CRATE" && cbindgen --quiet --config cbindgen.toml --crate diarc-ffi --output "$tmp" .)

if [ "${1:-}" = "--write" ]; then
    cp "$tmp" "$HEADER"
    echo "== wrote $HEADER"
    exit 0
fi
[ -f "$HEADER" ] || die "$HEADER missing: run scripts/ffi-header.sh --write"
if ! diff -u "$HEADER" "$tmp"; then
    die "crates/diarc-ffi/include/diarc.h is stale: run scripts/ffi-header.sh --write and commit it"
fi
echo "== crates/diarc-ffi/include/diarc.h is up to date (cbindgen $CBINDGEN_VERSION)"
