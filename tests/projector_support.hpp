#pragma once
// Projectors for the tests parametrised over the registry: a CPU projector made without a device, a
// device one (`vulkan`) on the tests' shared Vulkan context of either memory mode, so that one test body
// covers both. The SIMD ones refuse, saying "this CPU has no ...", where their instruction set is
// missing, and a device projector where the device lacks a feature it needs ("the Vulkan device
// lacks ..."): their tests are then skipped rather than failed.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "core/error.hpp"
#include "core/projector.hpp"
#include "tests/vulkan_fixture.hpp"

namespace strata {

inline bool projector_needs_vulkan(const std::string& name) { return Registry<Projector>::instance().find(name).needs_vulkan; }

inline ModuleInstance<Projector> make_test_projector(const std::string& name, const toml::table& params = {},
                                                     MemoryMode mode = MemoryMode::mapped) {
  VulkanContext* vulkan = projector_needs_vulkan(name) ? &testing_support::vulkan(mode) : nullptr;
  return create_module<Projector>(name, params, "test", vulkan);
}

// The memory modes a projector is tested in: one for a CPU projector, whose lists never meet a device.
inline std::vector<MemoryMode> projector_memory_modes(const std::string& name) {
  if (projector_needs_vulkan(name)) return {MemoryMode::mapped, MemoryMode::staged};
  return {MemoryMode::mapped};
}

inline bool runs_here(const std::string& projector) {
  try {
    make_test_projector(projector);
    return true;
  } catch (const Error& e) {
    const std::string what = e.what();
    if (what.find("this CPU has no") != std::string::npos || what.find("the Vulkan device lacks") != std::string::npos) return false;
    throw;
  }
}

// Skips a projector this machine cannot run; fails a device projector's test that made the validation
// layer speak.
class RegisteredProjectorTest : public testing::TestWithParam<std::string> {
 protected:
  void SetUp() override {
    if (!runs_here(GetParam())) GTEST_SKIP() << GetParam() << " needs an instruction set or device feature this machine lacks";
    device_ = projector_needs_vulkan(GetParam());
    if (device_) watch_.start();
  }
  void TearDown() override {
    if (device_) watch_.check();
  }

 private:
  testing_support::ValidationWatch watch_;
  bool device_ = false;
};

}  // namespace strata
