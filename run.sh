#!/usr/bin/env bash
# law_nav entry point for a fresh machine: `./run.sh demo [args]` or `./run.sh test [pytest args]`.
# Each call first makes sure .venv exists with the pinned requirements (idempotent).
set -euo pipefail
cd "$(dirname "$0")"
VENV=$(realpath -m "${LAW_NAV_VENV:-.venv}")
stamp="$VENV/.law_nav-requirements"
if [ ! -x "$VENV/bin/python" ] || ! cmp -s requirements.txt "$stamp"; then
  python3.11 -m venv "$VENV" 2>/dev/null || python3 -m venv "$VENV"
  "$VENV/bin/pip" install -q --disable-pip-version-check -r requirements.txt
  "$VENV/bin/pip" install -q --disable-pip-version-check --no-deps -e .
  cp requirements.txt "$stamp"
fi
export VIRTUAL_ENV="$VENV" PATH="$VENV/bin:$PATH"
export AMENT_PREFIX_PATH="$VIRTUAL_ENV${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}"
cmd=${1:-demo}; shift || true
case "$cmd" in
  demo) exec law-nav demo "$@" ;;
  test) ruff check . && exec python -m pytest -q --durations=15 "$@" ;;
  *) echo "usage: ./run.sh demo [args] | ./run.sh test [pytest args]" >&2; exit 2 ;;
esac
