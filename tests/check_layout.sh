#!/usr/bin/env bash
# The dependency rules of DESIGN.md "Code layout", checked over the direct includes of a source tree
# (default: this repository). Prints each broken rule with the line that breaks it; exits 1 if any.
# tests/check_layout_test.sh runs it on small trees that break each rule once.
set -u
root=${1:-$(cd "$(dirname "$0")/.." && pwd)}
cd "$root" || exit 2

# The source folders (build folders and outputs are not sources).
wings=$(for d in cli core projectors sorters compositors viewer bench tests; do [ -d "$d" ] && echo "$d"; done)

# Every quoted include of the tree's sources: "file:line:included path".
includes() {
  grep -rnE --include='*.hpp' --include='*.cpp' --include='*.h' --include='*.comp' --include='*.glsl' \
    '^[[:space:]]*#[[:space:]]*include[[:space:]]+"' "$@" 2>/dev/null |
    sed -E 's/^([^:]+:[0-9]+):[[:space:]]*#[[:space:]]*include[[:space:]]+"([^"]+)".*/\1:\2/'
}
# Direct files of a folder (not its subfolders).
top_files() { find "$1" -maxdepth 1 -type f \( -name '*.hpp' -o -name '*.cpp' -o -name '*.h' \) 2>/dev/null; }

report() {  # rule, then "file:line:include" lines on stdin
  local rule=$1 line
  while IFS= read -r line; do
    [ -n "$line" ] && echo "layout: $rule: ${line%:*} includes \"${line##*:}\""
  done
}

checks() {

# Includes are written from the repository root; only generated shader headers (build folder) are not.
includes $wings | grep -v '\.spv\.h$' | while IFS= read -r line; do
  [ -e "${line##*:}" ] || echo "$line"
done | report 'an include not written from the repository root'

# core/ never includes the module families, the front ends, bench or tests.
[ -d core ] && includes core | grep -E ':(cli|bench|viewer|projectors|sorters|compositors|tests)/' |
  report 'core/ includes a wing that depends on it'

# The core root (the shared types and interfaces) needs only itself and core/mesh/.
files=$(top_files core)
[ -n "$files" ] && includes $files | grep -E ':core/' | grep -vE ':core/[^/]+$|:core/mesh/' |
  report 'the core root includes a core folder other than core/mesh/'

# core/mesh/ needs nothing of core/ outside itself but error.hpp.
[ -d core/mesh ] && includes core/mesh | grep -E ':core/' | grep -vE ':core/mesh/|:core/error\.hpp$' |
  report 'core/mesh/ includes core/ beyond itself and error.hpp'

# core/vulkan/ builds on the root and the mesh, not on the pipeline or MPI.
[ -d core/vulkan ] && includes core/vulkan | grep -E ':core/(pipeline|distributed)/' |
  report 'core/vulkan/ includes the pipeline or the distributed wing'

# One frame in one process knows nothing of MPI.
[ -d core/pipeline ] && includes core/pipeline | grep -E ':core/distributed/' |
  report 'core/pipeline/ includes core/distributed/'

# No module family includes another family's files.
for family in projectors sorters compositors; do
  [ -d "$family" ] || continue
  others=$(echo projectors sorters compositors | tr ' ' '\n' | grep -v "^$family$" | paste -sd'|')
  includes "$family" | grep -E ":($others)/" | report "$family/ includes another module family"
done

# <mpi.h> directly only in core/distributed/; Vulkan headers only in core/vulkan/, the GPU modules (the
# module families) and the viewer.
grep -rnE --include='*.hpp' --include='*.cpp' --include='*.h' '^[[:space:]]*#[[:space:]]*include[[:space:]]*<mpi\.h>' $wings 2>/dev/null |
  grep -vE '^core/distributed/' | sed -E 's/:[[:space:]]*#.*$/:mpi.h/' |
  report '<mpi.h> outside core/distributed/'
grep -rnE --include='*.hpp' --include='*.cpp' --include='*.h' '^[[:space:]]*#[[:space:]]*include[[:space:]]*<vulkan/' $wings 2>/dev/null |
  grep -vE '^(core/vulkan|projectors|sorters|compositors|viewer)/' | sed -E 's/:[[:space:]]*#[^<]*<([^>]+)>.*$/:\1/' |
  report 'a Vulkan header outside core/vulkan/, the modules and the viewer'
}

found=$(checks)
[ -z "$found" ] && exit 0
echo "$found"
exit 1
