#!/usr/bin/env bash
# Runs the tests of the C extensions (the Marshal decoder, the canonical JSON
# encoder, the CDR) against builds with AddressSanitizer and UBSan: any out-of-bounds
# read, use after free or undefined behaviour on the corpus, the stress corpus
# or the corrupted and truncated inputs aborts the run. Needs the venv of
# scripts/setup.sh.
set -euo pipefail
cd "$(dirname "$0")/.."
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
CFLAGS="-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer -O1 -g" \
LDFLAGS="-fsanitize=address,undefined" \
  .venv/bin/python setup.py -q build --build-base "$work/build" --build-lib "$work/lib" >/dev/null
so=$(find "$work/lib" -name '_cdecoder*.so')
[ -n "$so" ] || { echo "asan_check: the C decoder did not build" >&2; exit 1; }
export PYTHONPATH="$work/lib" ROBY_LOG_BRIDGE_DECODER=c
export LD_PRELOAD="$(gcc -print-file-name=libasan.so):$(gcc -print-file-name=libubsan.so)"
export ASAN_OPTIONS=detect_leaks=0:abort_on_error=1
repo=$PWD
cd "$work"   # not the checkout: the package must come from the instrumented build
"$repo/.venv/bin/python" -c "
import roby_log_bridge.ruby_marshal._cdecoder as c, sys
assert c.__file__ == sys.argv[1], (c.__file__, sys.argv[1])" "$so"
"$repo/.venv/bin/python" -c "
import roby_log_bridge.mapping._cjson as j, roby_log_bridge.mapping._cdr as c, sys
assert j.__file__.startswith(sys.argv[1]), j.__file__
assert c.__file__.startswith(sys.argv[1]), c.__file__" "$work/lib"
"$repo/.venv/bin/python" -m pytest -q -p no:cacheprovider -m "" "$repo/test/test_marshal_compiled.py" \
  "$repo/test/test_marshal_bounds.py" "$repo/test/test_marshal_oracle.py" "$repo/test/test_reader.py" \
  "$repo/test/test_expansion.py" "$repo/test/test_messages_compiled.py" \
  "$repo/test/test_canonical_json.py" "$repo/test/test_mapping.py" \
  "$repo/test/test_mapping_fast.py" "$repo/test/test_cdr_compiled.py"
