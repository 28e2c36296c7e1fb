#!/usr/bin/env bash
# check_layout.sh must pass a tree that keeps DESIGN.md's rules and fail each tree that breaks one of them,
# naming the rule; then it must pass this repository.
set -u
here=$(cd "$(dirname "$0")" && pwd)
check=$here/check_layout.sh
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
failures=0
n=0

# A small tree that keeps every rule.
clean_tree() {
  local t=$1
  mkdir -p "$t"/core/{mesh,vulkan,pipeline,distributed} "$t"/{cli,projectors,sorters,compositors,viewer,bench,tests}
  echo '#pragma once' > "$t/core/error.hpp"
  printf '#pragma once\n#include "core/error.hpp"\n' > "$t/core/mesh/mesh.hpp"
  printf '#pragma once\n#include "core/mesh/mesh.hpp"\n' > "$t/core/projector.hpp"
  printf '#pragma once\n#include <vulkan/vulkan.h>\n#include "core/projector.hpp"\n' > "$t/core/vulkan/context.hpp"
  printf '#pragma once\n#include "core/vulkan/context.hpp"\n' > "$t/core/pipeline/pipeline.hpp"
  printf '#include <mpi.h>\n#include "core/pipeline/pipeline.hpp"\n' > "$t/core/distributed/run.cpp"
  printf '#include "core/projector.hpp"\n#include "kernel.spv.h"\n' > "$t/projectors/a_projector.cpp"
  printf '#include "core/vulkan/context.hpp"\n' > "$t/sorters/a_sorter.cpp"
  printf '#include "core/pipeline/pipeline.hpp"\n#include "bench/runner.hpp"\n' > "$t/cli/main.cpp"
  echo '#pragma once' > "$t/bench/runner.hpp"
}

expect() {  # name, expected status, expected text (empty: none), tree
  local name=$1 status=$2 text=$3 tree=$4 out rc
  out=$("$check" "$tree" 2>&1); rc=$?
  if [ "$rc" -ne "$status" ] || { [ -n "$text" ] && ! grep -qF -- "$text" <<< "$out"; }; then
    echo "FAIL $name: status $rc (want $status), output:"; echo "$out"
    failures=$((failures + 1))
  else
    echo "ok   $name"
  fi
}

clean_tree "$work/clean"
expect 'a tree that keeps every rule' 0 '' "$work/clean"

# Each case: a name, the rule's message, and the one file (path, content) that breaks it.
cases=(
  'bare include|not written from the repository root|core/batch.cpp|#include "error.hpp"'
  'core includes a module|core/ includes a wing that depends on it|core/batch.cpp|#include "projectors/a_projector.cpp"'
  'core includes bench|core/ includes a wing that depends on it|core/pipeline/run.cpp|#include "bench/runner.hpp"'
  'root includes vulkan|the core root includes a core folder other than core/mesh/|core/sorter.hpp|#include "core/vulkan/context.hpp"'
  'mesh includes the root|core/mesh/ includes core/ beyond itself|core/mesh/reader.cpp|#include "core/projector.hpp"'
  'vulkan includes the pipeline|core/vulkan/ includes the pipeline|core/vulkan/lists.cpp|#include "core/pipeline/pipeline.hpp"'
  'pipeline includes MPI wing|core/pipeline/ includes core/distributed/|core/pipeline/record.cpp|#include "core/distributed/run.cpp"'
  'sorter includes a compositor|sorters/ includes another module family|sorters/b_sorter.cpp|#include "compositors/x.hpp"'
  'projector includes a sorter|projectors/ includes another module family|projectors/b.cpp|#include "sorters/a_sorter.cpp"'
  'mpi.h in the pipeline|<mpi.h> outside core/distributed/|core/pipeline/p.cpp|#include <mpi.h>'
  'mpi.h in the cli|<mpi.h> outside core/distributed/|cli/other.cpp|#include <mpi.h>'
  'vulkan.h in the core root|a Vulkan header outside core/vulkan/|core/image.cpp|#include <vulkan/vulkan.h>'
  'vulkan.h in mesh|a Vulkan header outside core/vulkan/|core/mesh/m.cpp|#include <vulkan/vulkan_core.h>'
)
for c in "${cases[@]}"; do
  IFS='|' read -r name text file content <<< "$c"
  tree="$work/case$((++n))"
  clean_tree "$tree"
  # A target the include names must exist, so that only the rule under test is broken.
  mkdir -p "$tree/compositors" && echo '#pragma once' > "$tree/compositors/x.hpp"
  mkdir -p "$(dirname "$tree/$file")" && echo "$content" > "$tree/$file"
  expect "$name" 1 "$text" "$tree"
done

expect 'this repository' 0 '' "$here/.."
exit $((failures > 0))
