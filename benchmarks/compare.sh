#!/bin/sh
# Side by side: run a benchmark script on this checkout and on another revision, alternately.
#
#   benchmarks/compare.sh REV [ROUNDS] -- SCRIPT [ARGS...]
#   e.g. benchmarks/compare.sh c0b23a1 2 -- benchmarks/dynamic.py --runs 200
#
# REV is checked out (read-only use) into a temporary git worktree; both runs use this
# checkout's .venv and this checkout's copy of SCRIPT, and PYTHONPATH picks which gwac source
# tree is imported. Timings on a shared machine drift: compare only rows of one round.
set -eu
rev=$1; shift
rounds=1
if [ "$1" != "--" ]; then rounds=$1; shift; fi
[ "$1" = "--" ] && shift
here=$(cd "$(dirname "$0")/.." && pwd)
py="$here/.venv/bin/python"
script=$(cd "$(dirname "$1")" && pwd)/$(basename "$1"); shift
tmp=$(mktemp -d)
trap 'git -C "$here" worktree remove --force "$tmp/old" >/dev/null 2>&1 || true; rm -rf "$tmp"' EXIT
git -C "$here" worktree add --detach "$tmp/old" "$rev" >/dev/null 2>&1
i=1
while [ "$i" -le "$rounds" ]; do
    for which in "$rev" "this checkout"; do
        src="$here/src"
        [ "$which" = "$rev" ] && src="$tmp/old/src"
        echo "== $which (round $i)"
        (cd "$tmp" && PYTHONPATH="$src" "$py" "$script" "$@")
    done
    i=$((i + 1))
done
