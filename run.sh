#!/usr/bin/env bash
# law_nav entry point for a fresh machine: `./run.sh demo [args]` or `./run.sh test [pytest args]`.
# Each call first makes sure .venv exists with the pinned requirements and the interface package
# law_nav_interfaces/ built into it with CMake (idempotent: each step is redone only when its inputs
# changed).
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
# law_nav_interfaces installs into the venv itself (its lib/ is on the ROS wheels' library path)
built="$VENV/.law_nav-interfaces"
sources=$(cd law_nav_interfaces && find . -type f | sort | xargs sha256sum | sha256sum)
if [ "$sources" != "$(cat "$built" 2>/dev/null)" ]; then
  cmake -S law_nav_interfaces -B "$VENV/build/law_nav_interfaces" -DCMAKE_INSTALL_PREFIX="$VENV" \
    -DCMAKE_PREFIX_PATH="$VENV" -DBUILD_TESTING=OFF -DPython3_EXECUTABLE="$VENV/bin/python" >/dev/null
  cmake --build "$VENV/build/law_nav_interfaces" --parallel >/dev/null
  cmake --install "$VENV/build/law_nav_interfaces" >/dev/null
  echo "$sources" > "$built"
fi
cmd=${1:-demo}; shift || true
case "$cmd" in
  demo) exec law-nav demo "$@" ;;
  test) ruff check . && exec python -m pytest -q --durations=15 "$@" ;;
  *) echo "usage: ./run.sh demo [args] | ./run.sh test [pytest args]" >&2; exit 2 ;;
esac
