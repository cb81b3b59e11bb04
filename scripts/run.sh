#!/usr/bin/env bash
# Set up everything on a fresh machine and run the main job:
#     bash scripts/run.sh [GRAPH]
# With a screen: opens the editor on GRAPH (default: the curve-morph example).
# Without one (no DISPLAY, or NODEGRAPH_MORPH_HEADLESS=1): a headless demo that validates,
# evaluates and bakes every example graph in graphs/ into out/.
set -euo pipefail
cd "$(dirname "$0")/.."

PYTHON=${PYTHON:-python3}
if [ ! -x .venv/bin/python ]; then
    "$PYTHON" -m venv .venv
fi
.venv/bin/python -m pip install -q --upgrade pip >/dev/null 2>&1 || true
.venv/bin/python -m pip install -q -e '.[gui,pipeline,fast]'
NGM=.venv/bin/nodegraph-morph

default_graph=graphs/ict_jaw_morph.json
[ -f "$default_graph" ] || default_graph=graphs/linear_morph.json
graph=${1:-$default_graph}

has_screen() {
    [ "${NODEGRAPH_MORPH_HEADLESS:-0}" != "1" ] || return 1
    [ -n "${DISPLAY:-}" ] || [ -n "${WAYLAND_DISPLAY:-}" ] || [ "$(uname)" = "Darwin" ]
}

if has_screen; then
    exec "$NGM" edit "$graph"
fi

echo "No screen found: running the headless demo (outputs in out/)."
mkdir -p out
for g in graphs/*.json; do
    name=$(basename "$g" .json)
    echo
    echo "== $g"
    "$NGM" validate "$g"
    "$NGM" info "$g"
    start=$(.venv/bin/python -c "import nodegraph_morph as n, sys; g = n.load(sys.argv[1]); \
s = g.settings; print(f'{s.frame_start:g} {s.frame_end:g} {(s.frame_start + s.frame_end) / 2:g}')" "$g")
    read -r first last mid <<<"$start"
    "$NGM" eval "$g" --frame "$mid" -o "out/${name}_frame${mid}.obj" --stats
    "$NGM" bake "$g" --frames "${first}:${last}" -o "out/${name}" --format obj
done
echo
echo "Done. Open the OBJ files in out/ in any 3D tool, or run 'bash scripts/run.sh' on a machine"
echo "with a screen for the editor."
