// The Vulkan loader unloads the validation layer with each instance, and what its synchronisation checks
// keep for the process is then reported by LeakSanitizer (make test-asan) from an unnamed module that no
// suppression can match. Opened here once, never to be unloaded (and local, so that none of its symbols
// stands in for the loader's), it stays mapped and tests/lsan.supp names it.
#include <dlfcn.h>

namespace {
[[maybe_unused]] void* const kept_layer = dlopen("libVkLayer_khronos_validation.so", RTLD_NOW | RTLD_LOCAL | RTLD_NODELETE);
}  // namespace
