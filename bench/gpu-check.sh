#!/bin/bash
# One short, prepared run for a machine with a real GPU: the GPU tests (both memory modes, validation layer
# on), the sorter and compositor microbenchmarks and a small benchmark matrix, within a time budget, all
# written into one folder named for the card. Three ways to run it:
#
#   bench/gpu-check.sh bundle [OUT.tar.gz]                      here: a Release build and everything it needs
#                                                               to run elsewhere, in one archive (default
#                                                               .gpu-bundle/strata-bundle.tar.gz, at most 60 MiB)
#   bench/gpu-check.sh device BUNDLE_DIR|BUNDLE.tar.gz OUT_DIR [BUDGET_SECONDS]
#                                                               there: unpack (a .tar.gz) and run; default 290 s
#   bench/gpu-check.sh [OUT_DIR] [BUDGET_SECONDS]               one machine with strata's packages installed
#                                                               (deps/install.sh): build in build-gpu and run
#                                                               the whole test suite, the benchmarks, the
#                                                               default matrix and the report; default
#                                                               out/gpu-check, 290 s
#
# The device half is for a bare machine (the device tool's: a driver, a compiler and Python, none of
# strata's packages, no Vulkan loader, no network). It writes OUT_DIR/<card>/ with four files, within what
# that tool brings back (8 files, 2 folders deep): gpu-check.md (machine, steps, test counts),
# sorters-<card>.md, compositors-<card>.md and results.tar.gz, which holds <card>/ in full (those three,
# the benchmarks' JSON, the test report, the log, the matrix's results and report):
#   tar xzf OUT_DIR/<card>/results.tar.gz -C bench/results/      makes bench/results/<card>/
#
# Each step runs under what is left of the budget, so the script ends in time with partial results rather
# than running over; the matrix is resumable, a second run finishes it. On lavapipe (how it is checked
# here) the matrix stops at the budget. Never part of CI.
set -uo pipefail

# The folder the bundle's programs find their data in: compiled into strata_tests and the benchmarks
# (STRATA_DATA_ROOT, an absolute path), so the device half puts the bundle there, unpacked or linked.
default_root=/tmp/strata-bundle

# ---------------------------------------------------------------------------------------------------------
# Steps under a budget (shared by the device half and the one-machine run).
left() { echo $(( budget - ($(date +%s) - start) )); }
step() {  # [cap=SECONDS] step NAME COMMAND...: runs under the time left (and cap), records verdict and seconds
  local name=$1; shift
  local t0 limit rc verdict
  t0=$(date +%s)
  limit=$(left)
  if [ -n "${cap:-}" ] && (( cap < limit )); then limit=$cap; fi
  if (( limit <= 5 )); then echo "$name: skipped (budget spent)" | tee -a "$res/steps.txt"; return 0; fi
  echo "== $name (up to ${limit}s)" | tee -a "$log"
  timeout "$limit" "$@" >> "$log" 2>&1
  rc=$?
  verdict=ok
  (( rc == 124 )) && verdict="stopped at the budget (${limit} s)"
  (( rc != 0 && rc != 124 )) && verdict="failed (exit $rc)"
  echo "$name: $verdict, $(( $(date +%s) - t0 )) s" | tee -a "$res/steps.txt"
  return 0
}
card_of() {  # the first device of `strata devices`: "0: NVIDIA H100 80GB HBM3 (discrete GPU)" -> its name
  head -1 "$1" | sed -E 's/^0: //; s/ \(.*//'
}
tag_of() { echo "$1" | tr 'A-Z ' 'a-z-' | tr -cd 'a-z0-9-'; }
machine_lines() {
  echo "date: $(date -u +%FT%TZ)"
  echo "host: $(uname -srm)"
  echo "cpu: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | sed 's/^ //') x $(nproc)"
  echo "memory: $(awk '/MemTotal/ {printf "%.1f GiB", $2 / 1048576}' /proc/meminfo)"
  echo "load average at start: $(cut -d' ' -f1-3 /proc/loadavg)"
  if command -v nvidia-smi > /dev/null; then
    echo "nvidia-smi: $(nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv,noheader 2>&1 | head -4 | tr '\n' ';')"
  fi
}

# ---------------------------------------------------------------------------------------------------------
# Here: the bundle.
bundle() {
  cd "$(dirname "$0")/.." || return 1
  local out=${1:-.gpu-bundle/strata-bundle.tar.gz}
  local build=${BUILD_DIR:-build-bundle}
  local root=${GPU_CHECK_ROOT:-$default_root}
  local exes="strata tests/strata_tests bench/sorter_benchmark bench/compositor_benchmark"
  for tool in cmake ninja glslangValidator ldd; do
    command -v "$tool" > /dev/null || { echo "gpu-check: $tool is missing: run deps/install.sh first" >&2; return 1; }
  done
  echo "gpu-check bundle: Release build in $build (data root compiled in: $root)"
  cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DSTRATA_DATA_ROOT="$root" > /dev/null || return 1
  cmake --build "$build" -j "$(nproc)" --target strata strata_tests sorter_benchmark compositor_benchmark || return 1

  local tmp stage
  tmp=$(mktemp -d)
  stage=$tmp/strata-bundle
  mkdir -p "$stage"/{bin,lib/fallback,lib/extra,layers,bench,tests}
  local e
  for e in $exes; do cp "$build/$e" "$stage/bin/"; done
  strip --strip-unneeded "$stage"/bin/* 2> /dev/null

  # The Khronos validation layer: strata's GPU tests turn it on and fail without it. Its manifest points at
  # the library beside it (a relative library_path is read from the manifest's folder).
  local layer_json
  layer_json=$(ls /usr/share/vulkan/explicit_layer.d/VkLayer_khronos_validation.json /etc/vulkan/explicit_layer.d/VkLayer_khronos_validation.json 2> /dev/null | head -1)
  [ -n "$layer_json" ] || { echo "gpu-check: the validation layer is not installed (vulkan-validationlayers)" >&2; return 1; }
  local layer_lib
  layer_lib=$(ldconfig -p | awk '/libVkLayer_khronos_validation.so / {print $NF; exit}')
  [ -f "$layer_lib" ] || layer_lib=/usr/lib/$(gcc -dumpmachine 2> /dev/null || echo x86_64-linux-gnu)/libVkLayer_khronos_validation.so
  cp -L "$layer_lib" "$stage/layers/"
  sed -E 's#"library_path": *"[^"]*"#"library_path": "./libVkLayer_khronos_validation.so"#' "$layer_json" > "$stage/layers/VkLayer_khronos_validation.json"

  # Shared libraries, from ldd over the programs and the layer. glibc's own (libc, libm, libpthread, libdl,
  # librt, libresolv, libutil, the loader) stay behind: every Linux has them, and a copy from here could
  # not be mixed with the device's. libstdc++ and libgcc_s go to lib/fallback, used only where the device
  # lacks them or has older ones (the device half asks ldd): they are backward compatible, the device's
  # image (Ubuntu 24.04, GCC 13/14) is likely newer than this machine's (Debian 12, GCC 12), and its
  # own driver libraries may need its newer ones, so forcing ours on everything could break them. The
  # rest (the Vulkan loader libvulkan.so.1 among them: the library of the libvulkan1 .deb the device
  # README names, taken from here so no dpkg -x is needed there) go to lib/ and are preferred.
  local glibc='^(linux-vdso\.so|ld-linux|libc\.so|libm\.so|libmvec\.so|libpthread\.so|libdl\.so|librt\.so|libresolv\.so|libutil\.so|libanl\.so|libnsl\.so|libBrokenLocale\.so)'
  local missing
  missing=$(ldd "$stage"/bin/* "$stage"/layers/*.so | grep 'not found' | sort -u)
  [ -z "$missing" ] || { echo "gpu-check: libraries not found here: $missing" >&2; return 1; }
  local name path
  while read -r name path; do
    [[ $name =~ $glibc ]] && continue
    case $name in
      libstdc++.so.*|libgcc_s.so.*) cp -L "$path" "$stage/lib/fallback/$name" ;;
      *) cp -L "$path" "$stage/lib/$name" ;;
    esac
  done < <(ldd "$stage"/bin/* "$stage"/layers/*.so | awk '$2 == "=>" && $3 ~ /^\// {print $1, $3}' | sort -u)
  # What NVIDIA's Vulkan driver (libGLX_nvidia.so.0) needs beside glibc and a bare image may lack
  # (libglvnd's dispatcher, libX11, libXext and theirs): in lib/extra, used only if ldd finds the driver's
  # library missing one of them.
  local x
  for x in libGLdispatch.so.0 libX11.so.6 libXext.so.6; do
    path=$(ldconfig -p | awk -v n="$x" '$1 == n && /x86-64/ {print $NF; exit}')
    [ -f "$path" ] || { echo "gpu-check: $x not found here (it goes to lib/extra); skipped" >&2; continue; }
    cp -L "$path" "$stage/lib/extra/$x"
    while read -r name path; do
      [[ $name =~ $glibc ]] || [ -e "$stage/lib/$name" ] || [ -e "$stage/lib/fallback/$name" ] || cp -L "$path" "$stage/lib/extra/$name"
    done < <(ldd "$path" | awk '$2 == "=>" && $3 ~ /^\// {print $1, $3}')
  done

  # Scenes, meshes and the summaries' scripts; the tests and benchmarks read configs/ and tests/data/ at
  # the data root compiled in.
  cp -r configs "$stage/"
  cp -r tests/data "$stage/tests/"
  cp bench/summarize_sorters.py bench/summarize_compositors.py bench/summary_header.py bench/method_table.py bench/report.py "$stage/bench/"
  cp bench/gpu-check.sh "$stage/gpu-check.sh"
  # The GPU tests: every suite of the test files that use Vulkan (the VulkanTest fixture, both memory modes
  # in test_memory_modes.cpp, the projector suites through projector_support.hpp, which hold the vulkan
  # projector's), found from the sources so a new suite there is picked up.
  local files suites filter=""
  files=$(grep -l -E 'vulkan_fixture\.hpp|projector_support\.hpp|vulkan\(' tests/test_*.cpp)
  suites=$(sed -nE 's/^(TEST|TEST_F|TEST_P|TYPED_TEST)\(([A-Za-z0-9_]+),.*/\2/p' $files | sort -u)
  for e in $suites; do filter+="$e.*:*/$e.*:"; done
  echo "${filter%:}" > "$stage/gpu-tests.filter"
  cat > "$stage/run.sh" << 'EOF'
#!/bin/bash
# The device half, from this unpacked bundle: run.sh OUT_DIR [BUDGET_SECONDS] (see gpu-check.sh).
here=$(cd "$(dirname "$0")" && pwd)
exec "$here/gpu-check.sh" device "$here" "$@"
EOF
  chmod +x "$stage/run.sh" "$stage/gpu-check.sh"
  {
    echo "root: $root"
    echo "git: $(git rev-parse HEAD 2> /dev/null)$(git diff --quiet HEAD 2> /dev/null || echo -dirty)"
    echo "built: $(date -u +%FT%TZ) on $(uname -srm), $(ldd --version | head -1)"
    echo "compiler: $(grep -m1 CMAKE_CXX_COMPILER: "$build/CMakeCache.txt" | cut -d= -f2) $("$(grep -m1 CMAKE_CXX_COMPILER: "$build/CMakeCache.txt" | cut -d= -f2)" -dumpfullversion 2> /dev/null)"
    echo "vulkan loader: $(readlink -f "$(ldconfig -p | awk '/libvulkan.so.1 / {print $NF; exit}')" | xargs basename)"
    echo "validation layer: $(grep -m1 api_version "$layer_json" | tr -d ' ",' | cut -d: -f2)"
    echo "gpu tests: $(echo $suites | tr ' ' ',')"
    git status --short 2> /dev/null | sed 's/^/changed: /'
  } > "$stage/bundle.txt"
  echo ".strata-bundle" > "$stage/.strata-bundle"

  # lavapipe (or any driver of this machine) must not travel: the device has its own ICD.
  if find "$stage" \( -iname '*icd*' -o -name '*lvp*' -o -name 'libvulkan_*' \) | grep -q .; then
    echo "gpu-check: a Vulkan driver found its way into the bundle" >&2; return 1
  fi
  mkdir -p "$(dirname "$out")"
  tar czf "$out" -C "$tmp" strata-bundle || return 1
  rm -rf "$tmp"
  local bytes
  bytes=$(stat -c %s "$out")
  echo "gpu-check bundle: $out, $(awk -v b="$bytes" 'BEGIN {printf "%.1f MiB", b / 1048576}') ($bytes bytes)"
  tar tzvf "$out" | awk '{printf "  %10d  %s\n", $3, $6}'
  if (( bytes > 60 * 1048576 )); then echo "gpu-check: the bundle is over 60 MiB (the device tool carries 64 MiB)" >&2; return 1; fi
}

# ---------------------------------------------------------------------------------------------------------
# There: the device half.
device() {
  local src=${1:?usage: gpu-check.sh device BUNDLE_DIR|BUNDLE.tar.gz OUT_DIR [BUDGET_SECONDS]}
  local out=${2:?usage: gpu-check.sh device BUNDLE_DIR|BUNDLE.tar.gz OUT_DIR [BUDGET_SECONDS]}
  budget=${3:-290}
  start=$(date +%s)
  mkdir -p "$out" && out=$(cd "$out" && pwd)
  local root=$default_root
  if [ -f "$src" ]; then
    # A tarball: unpacked into a clean folder at the data root (only a bundle of ours is replaced there).
    local peek
    peek=$(tar xzf "$src" -O strata-bundle/bundle.txt 2> /dev/null | sed -n 's/^root: //p')
    [ -n "$peek" ] || { echo "gpu-check: $src is not a strata bundle" >&2; return 1; }
    root=$peek
    if [ -e "$root" ] || [ -L "$root" ]; then
      [ -L "$root" ] || [ -e "$root/.strata-bundle" ] || { echo "gpu-check: $root exists and is not a bundle; not replacing it" >&2; return 1; }
      rm -rf "$root"
    fi
    mkdir -p "$root" && tar xzf "$src" -C "$root" --strip-components=1 || return 1
  else
    [ -f "$src/.strata-bundle" ] || { echo "gpu-check: $src is not an unpacked strata bundle" >&2; return 1; }
    src=$(cd "$src" && pwd)
    root=$(sed -n 's/^root: //p' "$src/bundle.txt")
    if [ "$(readlink -f "$root")" != "$src" ]; then
      # Elsewhere: the data root compiled in becomes a link to it.
      if [ -e "$root" ] || [ -L "$root" ]; then
        [ -L "$root" ] || [ -e "$root/.strata-bundle" ] || { echo "gpu-check: $root exists and is not a bundle; not replacing it" >&2; return 1; }
        rm -rf "$root"
      fi
      ln -s "$src" "$root" || return 1
    fi
  fi
  local b=$root
  cd "$b" || return 1

  # Libraries: the bundle's first; libstdc++/libgcc_s from it only where the system's are missing or too
  # old, X11/glvnd only where the driver's library lacks them (see the bundle half). Set for the bundle's
  # programs alone (bx), never exported: the system's python, tar and nvidia-smi keep their own libraries.
  local libpath=$b/lib
  local libs_note="bundle lib/"
  if LD_LIBRARY_PATH=$libpath ldd "$b"/bin/* "$b"/layers/*.so 2>&1 | grep -q 'not found'; then
    libpath+=:$b/lib/fallback; libs_note+=" + lib/fallback (the system's libstdc++/libgcc_s are missing or too old)"
  fi
  # The driver: NVIDIA's where it is there, else this machine's (lavapipe here), never one from the bundle.
  local icd=/usr/local/nvidia/share/vulkan/icd.d/nvidia_icd.json
  if [ -f "$icd" ]; then
    export VK_DRIVER_FILES=$icd
    [ -d /usr/local/nvidia/lib64 ] && libpath+=:/usr/local/nvidia/lib64
  elif [ -z "${VK_DRIVER_FILES:-}" ]; then
    VK_DRIVER_FILES=$(ls /usr/share/vulkan/icd.d/*.json /etc/vulkan/icd.d/*.json /usr/local/share/vulkan/icd.d/*.json 2> /dev/null | paste -sd:)
    export VK_DRIVER_FILES
  fi
  export VK_ICD_FILENAMES=$VK_DRIVER_FILES  # the same, for loaders older than VK_DRIVER_FILES
  local f lib lib_path
  for f in ${VK_DRIVER_FILES//:/ }; do
    lib=$(sed -nE 's/.*"library_path": *"([^"]*)".*/\1/p' "$f" | head -1)
    case $lib in
      /*) lib_path=$lib ;;
      */*) lib_path=$(dirname "$f")/$lib ;;
      *) lib_path=$(for d in ${libpath//:/ }; do [ -f "$d/$lib" ] && echo "$d/$lib"; done | head -1)
         [ -n "$lib_path" ] || lib_path=$(ldconfig -p | awk -v n="$lib" '$1 == n {print $NF; exit}') ;;
    esac
    if [ -z "$lib_path" ] || ! [ -f "$lib_path" ] || LD_LIBRARY_PATH=$libpath ldd "$lib_path" 2>&1 | grep -q 'not found'; then
      case :$libpath: in *:$b/lib/extra:*) ;; *) libpath+=:$b/lib/extra; libs_note+=" + lib/extra (for $lib)" ;; esac
    fi
  done
  export VK_LAYER_PATH=$b/layers
  local bx=(env "LD_LIBRARY_PATH=$libpath")
  unset VK_ADD_LAYER_PATH VK_INSTANCE_LAYERS VK_LOADER_LAYERS_ENABLE
  local python=${PYTHON:-python3}

  local work
  work=$(mktemp -d "${TMPDIR:-/tmp}/strata-gpu-check.XXXXXX")
  export XDG_RUNTIME_DIR=${XDG_RUNTIME_DIR:-$work/xdg-runtime}
  mkdir -p "$XDG_RUNTIME_DIR" && chmod 700 "$XDG_RUNTIME_DIR"
  "${bx[@]}" "$b/bin/strata" devices > "$work/devices.txt" 2>&1
  local card tag
  card=$(card_of "$work/devices.txt")
  if ! grep -q '^0: ' "$work/devices.txt"; then
    echo "gpu-check: no Vulkan device (VK_DRIVER_FILES=$VK_DRIVER_FILES):" >&2; cat "$work/devices.txt" >&2; return 1
  fi
  tag=$(tag_of "$card")
  res=$work/$tag
  mkdir -p "$res" && mv "$work/devices.txt" "$res/"
  log=$res/gpu-check.log
  : > "$log"; : > "$res/steps.txt"
  {
    echo "card: $card"
    machine_lines
    sed 's/^/bundle /' "$b/bundle.txt" | grep -v '^bundle changed:'
    echo "libraries: $libs_note (LD_LIBRARY_PATH=$libpath)"
    echo "vulkan drivers: $VK_DRIVER_FILES"
    echo "budget: $budget s"
  } > "$res/machine.txt"
  echo "gpu-check device: $card; results in $out/$tag"

  # Each step takes a share of the budget at most (what one leaves goes to the next), so that on a slow
  # device (lavapipe) every step still runs a while; the matrix leaves 15 s for the report and packing.
  mkdir -p "$work/run" && cd "$work/run" || return 1
  cap=$(( budget * 40 / 100 )) step gpu-tests "${bx[@]}" "$b/bin/strata_tests" --gtest_filter="$(cat "$b/gpu-tests.filter")" --gtest_output="xml:$res/tests.xml"
  cap=$(( budget * 25 / 100 )) step sorter-benchmark "${bx[@]}" "$b/bin/sorter_benchmark" --benchmark_out="$res/sorters-$tag.json" --benchmark_out_format=json
  summarize sorters
  cap=$(( budget * 15 / 100 )) step compositor-benchmark "${bx[@]}" "$b/bin/compositor_benchmark" --benchmark_out="$res/compositors-$tag.json" --benchmark_out_format=json
  summarize compositors
  # Issue 22's target: the 15.7 M-cell lattice at 1024², the whole frame on the device (vulkan projector,
  # the best device sorter, exact compositor), one timed frame after a warm-up for each of the two device
  # sorters that could be best there (bucketed's classes, radix): one process, so the frame's time is the
  # sum of its phases (DESIGN.md). Not parallel.frames, which would start MPI, whose plugins the bundle does
  # not carry. On a CPU device (lavapipe) a 16³ lattice at 256² instead, which shows the path runs and is no
  # figure.
  local wd_sets=(--set mesh.cells=138 --set image.width=1024 --set image.height=1024)
  grep -q '^0: .*(CPU)' "$res/devices.txt" && wd_sets=(--set mesh.cells=16 --set image.width=256 --set image.height=256)
  # bucketed once more with its lists put in visiting order first (list_order = visiting): what leaving
  # them as the device filled them (the default for an exact sorter) gains or costs on this device.
  local wd_run
  for wd_run in bucketed radix bucketed-visiting; do
    local wd_extra=()
    [ "$wd_run" != radix ] && wd_extra=(--set render.sorter.placement=device)
    [ "$wd_run" = bucketed-visiting ] && wd_extra+=(--set render.projector.list_order=visiting)
    cap=$(( budget * 8 / 100 )) step "whole-device-$wd_run" "${bx[@]}" "$b/bin/strata" render "$b/configs/default.toml" "${wd_sets[@]}" \
      --set render.projector.name=vulkan --set render.sorter.name=${wd_run%-visiting} "${wd_extra[@]}" \
      --set render.compositor.name=exact --set render.warmup=1 -o "$res/whole-device-$wd_run"
    [ "$wd_run" = radix ] || rm -f "$res/whole-device-$wd_run.exr"
  done
  whole_device_summary
  # Overlapped uploads (render.overlap_uploads) on and off: the same lattice projected on the CPU, sorted by
  # radix on the device in staged memory, in 8 batches or so, one timed frame each; the frames compared.
  local ov_sets=(--set mesh.cells=138 --set image.width=1024 --set image.height=1024 --set render.batch_segments=24000000)
  grep -q '^0: .*(CPU)' "$res/devices.txt" && ov_sets=(--set mesh.cells=16 --set image.width=256 --set image.height=256 --set render.batch_segments=40000)
  local ov
  for ov in true false; do
    cap=$(( budget * 6 / 100 )) step "overlap-uploads-$ov" "${bx[@]}" "$b/bin/strata" render "$b/configs/default.toml" "${ov_sets[@]}" \
      --set render.sorter.name=radix --set render.compositor.name=exact --set render.memory=\"staged\" --set render.overlap_uploads=$ov \
      --set render.warmup=1 -o "$res/overlap-uploads-$ov"
    [ "$ov" = false ] || rm -f "$res/overlap-uploads-$ov.exr"
    rm -f "$res/overlap-uploads-$ov.png"
  done
  overlap_summary
  # The same lattice, sorter and compositor projected on the CPU (overlap off) and on the device (the whole
  # frame there): issue 22's image agreement at the target's size, from frames already rendered.
  if [ -s "$res/whole-device-radix.exr" ] && [ -s "$res/overlap-uploads-false.exr" ]; then
    echo "whole device against CPU projection (radix, exact): $("${bx[@]}" "$b/bin/strata" compare "$res/overlap-uploads-false.exr" \
      "$res/whole-device-radix.exr" 2>&1 | tr -d '\n ' ) (within 1e-5 wanted)" | tee -a "$res/steps.txt"
  fi
  rm -f "$res/whole-device-radix.exr" "$res/overlap-uploads-false.exr"
  cap=$(( $(left) - 15 )) step matrix "${bx[@]}" "$b/bin/strata" bench "$b/configs/bench/gpu-check.toml" -o "$work/matrix"
  if [ -s "$work/matrix/results.json" ]; then
    if "$python" -c 'import matplotlib, numpy' 2> /dev/null; then
      step report "$python" "$b/bench/report.py" "$work/matrix" "$res/report"
    else
      echo "report: skipped (no matplotlib/numpy for $python; the matrix's results.json is kept)" | tee -a "$res/steps.txt"
    fi
    # The matrix's numbers and each scene's record and truth picture, not its meshes, EXRs or error maps.
    mkdir -p "$res/matrix"
    (cd "$work/matrix" && find . \( -name results.json -o -name results.csv -o -name scene.json -o -name truth.png \) -print0 |
      xargs -0 -r cp --parents -t "$res/matrix")
  else
    echo "report: skipped (the matrix finished no entry)" | tee -a "$res/steps.txt"
  fi
  echo "load average at end: $(cut -d' ' -f1-3 /proc/loadavg)" >> "$res/machine.txt"
  echo "total: $(( $(date +%s) - start )) s (budget $budget s)" >> "$res/machine.txt"
  summarize_device "$res" "$card" > "$res/gpu-check.md"

  # What comes back: four files (the device tool brings back 8, two folders deep).
  mkdir -p "$out/$tag"
  cp "$res/gpu-check.md" "$out/$tag/"
  local m
  for m in "$res/sorters-$tag.md" "$res/compositors-$tag.md"; do [ -s "$m" ] && cp "$m" "$out/$tag/"; done
  tar czf "$out/$tag/results.tar.gz" -C "$work" "$tag"
  if (( $(stat -c %s "$out/$tag/results.tar.gz") > 15 * 1048576 )); then  # over what comes back: drop the report's pictures
    tar czf "$out/$tag/results.tar.gz" -C "$work" --exclude="$tag/report/*.png" --exclude="$tag/report/index.html" "$tag"
  fi
  echo "gpu-check device: $(( $(date +%s) - start )) s, $out/$tag: $(cd "$out/$tag" && ls | tr '\n' ' ')"
  echo "  into bench/results/: tar xzf $out/$tag/results.tar.gz -C bench/results/"
  cat "$res/steps.txt"
  rm -rf "$work"
}

whole_device_summary() {  # the whole-device runs' frame time, frames per second, sort rate and bytes, from their records
  ls "$res"/whole-device-*.json > /dev/null 2>&1 || return 0
  "$python" - "$res" "$res/sorters-$tag.json" >> "$res/steps.txt" 2>> "$log" << 'EOF'
import glob, json, sys
# The device's copy bandwidth, as the sorter benchmark measured it (a copy kernel): the memory-bound limit of a
# sort is 32 B a segment over it.
bandwidth = None
try:
    bandwidth = next(b["copy_bandwidth"] for b in json.load(open(sys.argv[2]))["benchmarks"] if "copy_bandwidth" in b)
except (OSError, ValueError, StopIteration, KeyError):
    pass
rows = []
for path in sorted(glob.glob(sys.argv[1] + "/whole-device-*.json")):
    r = json.load(open(path))
    frame = sum(r["phases"].values())
    work = r["work"]["phases"]
    up = sum(w["host_to_device_bytes"] for w in work.values())
    down = sum(w["device_to_host_bytes"] for w in work.values())
    cells = r["stats"]["tets"]
    sorter = r["modules"]["sorter"]["name"]
    if r["modules"]["projector"]["params"].get("list_order") == "visiting":
        sorter += " (lists put in visiting order first)"
    rows.append((frame, sorter))
    print(f"whole device {path.rsplit('/', 1)[-1]}: {sorter}, {cells} cells, {r['stats']['segments']:,} segments, "
          f"frame {frame:.3f} s (the one timed frame's phases, which one process runs one after another), "
          f"{up:,} B to the device and {down:,} B back; {r['work'].get('lists', '')}")
    # Where the frame's time goes: each phase's wall seconds beside its kernels' GPU seconds; what is left is
    # the host's work and the submissions' latency (bench/host_overhead.py measures it on lavapipe).
    split = ", ".join(f"{ph} {r['phases'][ph]:.4f} (GPU {work.get(ph, {}).get('gpu_seconds', 0.0):.4f})"
                      for ph in ("project", "sort", "composite", "assemble") if ph in r["phases"])
    host = sum(r["phases"][ph] - work.get(ph, {}).get("gpu_seconds", 0.0) for ph in ("project", "sort", "composite", "assemble")
               if ph in r["phases"])
    print(f"whole device {path.rsplit('/', 1)[-1]}: phases s {split}; the host's part {1000 * host:.1f} ms")
    # Issue 21's target on these lists: the sort phase's GPU timestamps, the lists never leaving the device.
    sort_s, segments = work["sort"]["gpu_seconds"], r["stats"]["segments"]
    if sort_s > 0:
        rate = segments / sort_s / 1e9
        limit = f", {sort_s / (32 * segments / bandwidth):.1f}× the memory-bound limit (target within 3×)" if bandwidth else ""
        verdict = "" if cells and cells > 15_000_000 else ", not this scene"
        print(f"whole device {path.rsplit('/', 1)[-1]}: sort {sort_s:.4f} s of GPU timestamps = {rate:.3g} G segments/s "
              f"(target >= 3 on the 15.7 M-cell lattice at 1024²{verdict}){limit}")
if rows:
    frame, sorter = min(rows)
    fps = 1.0 / frame if frame > 0 else float("inf")
    verdict = "met" if fps >= 10 and cells and cells > 15_000_000 else "missed" if cells and cells > 15_000_000 else "not this scene"
    print(f"whole device: the faster sorter, {sorter}: frame {frame:.3f} s = {fps:.1f} frames/s, one frame each "
          f"(target >= 10 on the 15.7 M-cell lattice: {verdict})")
EOF
}

overlap_summary() {  # overlapped uploads on and off: periods and the time frames waited on uploads
  ls "$res"/overlap-uploads-*.json > /dev/null 2>&1 || return 0
  "$python" - "$res" >> "$res/steps.txt" 2>> "$log" << 'EOF'
import json, os, sys
got = {}
for ov in ("true", "false"):
    path = os.path.join(sys.argv[1], f"overlap-uploads-{ov}.json")
    if os.path.exists(path):
        r = json.load(open(path))
        got[ov] = (sum(r["phases"].values()), r["phases"]["upload"], r["tiles"]["batches"], r["work"]["uploads"])
for ov, (frame, upload, batches, uploads) in got.items():
    print(f"overlap uploads {ov}: frame {frame:.3f} s (its phases), upload {upload:.3f} s of it, {batches} batches, {uploads}")
if len(got) == 2:
    print(f"overlap uploads: frame on / off = {got['true'][0] / got['false'][0]:.3f} (one frame each: a single measurement)")
EOF
}

summarize() {  # summarize sorters|compositors: the benchmark's Markdown, its JSON first closed if cut off
  local json=$res/$1-$tag.json
  [ -s "$json" ] || return 0
  "$python" - "$json" >> "$res/steps.txt" 2>> "$log" << 'EOF'
import json, sys
path = sys.argv[1]
text = open(path).read()
try:
    json.loads(text)
except ValueError:  # stopped at the budget: keep the benchmarks written in full
    cut = text.rfind("\n    }")
    if cut < 0:
        sys.exit(1)
    data = json.loads(text[:cut] + "\n    }\n  ]\n}\n")
    data["context"]["partial"] = "stopped at the budget: the benchmarks run by then"
    json.dump(data, open(path, "w"), indent=2)
    print(f"  ({path.rsplit('/', 1)[-1]} closed after its {len(data['benchmarks'])} finished benchmarks)")
EOF
  "$python" "$b/bench/summarize_$1.py" "$json" > "$res/$1-$tag.md" 2>> "$log" || echo "  (summarize_$1.py failed, see the log)" >> "$res/steps.txt"
  if grep -q '"partial"' "$json"; then
    printf '\n*Stopped at the budget: only the benchmarks finished by then are here.*\n' >> "$res/$1-$tag.md"
  fi
}

summarize_device() {  # the Markdown summary of one device run
  local res=$1 card=$2
  echo "# gpu-check: $card"
  echo
  echo '```'
  cat "$res/machine.txt"
  echo '```'
  echo
  echo "## Steps"
  echo
  sed -E 's/^([^ ])/- \1/' "$res/steps.txt"
  if [ -s "$res/matrix/results.json" ]; then
    echo
    echo "## Matrix (configs/bench/gpu-check.toml, 1 timed frame an entry)"
    echo
    "${PYTHON:-python3}" - "$res/matrix/results.json" "$res/gpu-check.log" << 'EOF'
import json, re, sys
runs = json.load(open(sys.argv[1]))["runs"]
progress = re.findall(r"\] (\d+)/(\d+) ", open(sys.argv[2], errors="replace").read())
total = f" of {progress[-1][1]}" if progress else ""
ok = [r for r in runs if r.get("status") == "ok"]
print(f"{len(runs)} entries{total} run, {len(ok)} ok; the report's tables are in results.tar.gz (report/index.md).\n")
print("| scene | method | frame s | sort s | composite s | RMSE |")
print("| --- | --- | ---: | ---: | ---: | ---: |")
for r in runs:
    if r.get("status") != "ok":
        print(f"| {r.get('scene')} | {r.get('method')} {r.get('value') or ''} | {r.get('status')} | | | |")
        continue
    p, acc = r.get("phases", {}), r.get("accuracy", {})
    name = r["method"] + (f" = {r['value']}" if r.get("key") else "")
    print(f"| {r['scene']} | {name} | {r.get('total_s', 0):.4f} | {p.get('sort', 0):.4f} | {p.get('composite', 0):.4f} | {acc.get('rmse', float('nan')):.2e} |")
EOF
  fi
  if [ -s "$res/tests.xml" ]; then
    echo
    echo "## GPU tests"
    echo
    "${PYTHON:-python3}" - "$res/tests.xml" << 'EOF'
import sys, xml.etree.ElementTree as ET
root = ET.parse(sys.argv[1]).getroot()
n = lambda k: int(root.get(k, 0))
print(f"{n('tests')} tests, {n('failures')} failed, {n('errors')} errors, {n('disabled')} disabled, {n('skipped')} skipped, {float(root.get('time', 0)):.1f} s")
suites = sorted({s.get('name').split('/')[-1] for s in root.iter('testsuite')})
print(f"\nsuites: {', '.join(suites)}")
bad = [f"{c.get('classname')}.{c.get('name')}" for c in root.iter('testcase') if c.find('failure') is not None]
if bad:
    print("\nfailed:\n")
    for b in bad: print(f"- {b}")
EOF
  elif grep -q '^== gpu-tests' "$res/gpu-check.log"; then
    echo
    echo "## GPU tests (stopped before the end: counted from the log)"
    echo
    "${PYTHON:-python3}" - "$res/gpu-check.log" << 'EOF'
import re, sys
log = open(sys.argv[1], errors="replace").read()
part = log.split("== gpu-tests", 1)[1].split("\n== ", 1)[0]
ran = re.findall(r"^\[ RUN      \] (\S+)", part, re.M)
ok = re.findall(r"^\[       OK \] (\S+)", part, re.M)
bad = re.findall(r"^\[  FAILED  \] (\S+) \(", part, re.M)
planned = re.search(r"Running (\d+) tests? from", part)
print(f"{len(ok)} passed, {len(bad)} failed of {planned.group(1) if planned else '?'}; running when stopped: {ran[-1] if len(ran) > len(ok) + len(bad) else '-'}")
for b in bad: print(f"- failed: {b}")
EOF
  fi
  # What tests found out about the device (whether it flushes subnormals, ...), from their output.
  if grep -q '^device property: ' "$res/gpu-check.log"; then
    echo
    echo "## The device, as tests found it"
    echo
    sed -n 's/^device property: /- /p' "$res/gpu-check.log"
  fi
}

# ---------------------------------------------------------------------------------------------------------
# One machine, strata's packages installed: build in place and run everything from the build folder.
in_place() {
  cd "$(dirname "$0")/.." || return 1
  local out=${1:-out/gpu-check}
  budget=${2:-290}
  local build=${BUILD_DIR:-build-gpu}
  start=$(date +%s)
  res=$out
  mkdir -p "$res"
  export XDG_RUNTIME_DIR=${XDG_RUNTIME_DIR:-$PWD/$build/xdg-runtime}
  mkdir -p "$XDG_RUNTIME_DIR" && chmod 700 "$XDG_RUNTIME_DIR"
  log="$res/gpu-check.log"
  : > "$log"
  for tool in cmake ninja glslangValidator; do
    command -v "$tool" > /dev/null || { echo "gpu-check: $tool is missing: run deps/install.sh first" >&2; return 1; }
  done
  : > "$res/steps.txt"
  step build sh -c "cmake -S . -B '$build' -G Ninja -DCMAKE_BUILD_TYPE=Release > /dev/null && cmake --build '$build' -j $(nproc)"
  [ -x "$build/strata" ] || { echo "gpu-check: the build failed, see $log" >&2; return 1; }
  "$build/strata" devices > "$res/devices.txt" 2>&1
  local card tag
  card=$(card_of "$res/devices.txt")
  tag=$(tag_of "$card")
  {
    echo "card: $card"
    machine_lines
    echo "git: $(git rev-parse HEAD 2> /dev/null)$(git diff --quiet 2> /dev/null || echo -dirty)"
  } > "$res/machine.txt"
  # The tests that run shaders (all but the viewer, which needs a display, and MPI, which needs mpirun).
  step tests sh -c "cd '$build' && ctest -E '^(viewer|mpi)\.' -j $(nproc) --output-junit '$PWD/$res/tests.xml'"
  step sorter-benchmark "$build/bench/sorter_benchmark" --benchmark_out="$res/sorters-$tag.json" --benchmark_out_format=json
  [ -s "$res/sorters-$tag.json" ] && /usr/bin/python3 bench/summarize_sorters.py "$res/sorters-$tag.json" > "$res/sorters-$tag.md"
  step compositor-benchmark "$build/bench/compositor_benchmark" --benchmark_out="$res/compositors-$tag.json" --benchmark_out_format=json
  [ -s "$res/compositors-$tag.json" ] && /usr/bin/python3 bench/summarize_compositors.py "$res/compositors-$tag.json" > "$res/compositors-$tag.md"
  step matrix "$build/strata" bench configs/bench/default.toml -o "$res/bench"
  [ -s "$res/bench/results.json" ] && step report /usr/bin/python3 bench/report.py "$res/bench" "$res/report"
  echo "load average at end: $(cut -d' ' -f1-3 /proc/loadavg)" >> "$res/machine.txt"
  echo "gpu-check: $(( $(date +%s) - start )) s, results in $res ($card)"
  cat "$res/steps.txt"
}

case ${1:-} in
  bundle) shift; bundle "$@" ;;
  device) shift; device "$@" ;;
  -h|--help) sed -n '2,/^set -uo/p' "$0" | sed '$d; s/^# \{0,1\}//' ;;
  *) in_place "$@" ;;
esac
