#pragma once
// A directory of each test's own (ctest runs cases in parallel processes, and other builds' tests may run
// beside them, which must not clobber each other's files), removed when the test ends: ScratchDir for a
// test of any fixture, ScratchDirTest as a fixture.
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <cctype>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <utility>

namespace strata::testing_support {

// A new, empty folder under the temporary directory: <prefix><stamp>_<count>_<random>.
inline std::filesystem::path make_scratch_dir(const std::string& prefix) {
  static std::atomic<int> counter{0};
  const auto stamp = std::chrono::steady_clock::now().time_since_epoch().count();
  const std::filesystem::path dir = std::filesystem::temp_directory_path() /
                                    (prefix + std::to_string(stamp) + "_" + std::to_string(counter++) + "_" +
                                     std::to_string(std::random_device{}()));
  std::filesystem::create_directories(dir);
  return dir;
}

// The running test's own folder, strata_<suite>_<test>_<pid>_..., removed with everything in it when this
// goes out of scope (a failed assertion included).
class ScratchDir {
 public:
  ScratchDir() {
    std::string name = "strata";
    if (const auto* info = ::testing::UnitTest::GetInstance()->current_test_info())
      name += std::string("_") + info->test_suite_name() + "_" + info->name();
    for (char& c : name)
      if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
    path_ = make_scratch_dir(name + "_" + std::to_string(getpid()) + "_");
  }
  ~ScratchDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;

  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::filesystem::path& p) const { return path_ / p; }

 private:
  std::filesystem::path path_;
};

class ScratchDirTest : public ::testing::Test {
 protected:
  explicit ScratchDirTest(std::string prefix) : prefix_(std::move(prefix)) {}

  void SetUp() override { dir_ = make_scratch_dir(prefix_); }
  void TearDown() override {
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }

  std::filesystem::path file(const std::string& name) const { return dir_ / name; }

  std::filesystem::path write(const std::string& name, const std::string& contents) const {
    const std::filesystem::path p = file(name);
    std::ofstream out(p, std::ios::binary);
    out << contents;
    return p;
  }

  std::filesystem::path dir_;

 private:
  std::string prefix_;
};

inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

}  // namespace strata::testing_support
