#pragma once
// A fixture whose every test gets a directory of its own (ctest runs cases in parallel processes, which must
// not clobber each other's files), removed when the test ends.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <utility>

namespace strata::testing_support {

class ScratchDirTest : public ::testing::Test {
 protected:
  explicit ScratchDirTest(std::string prefix) : prefix_(std::move(prefix)) {}

  void SetUp() override {
    static std::atomic<int> counter{0};
    const auto stamp = std::chrono::steady_clock::now().time_since_epoch().count();
    dir_ = std::filesystem::temp_directory_path() / (prefix_ + std::to_string(stamp) + "_" + std::to_string(counter++) +
                                                     "_" + std::to_string(std::random_device{}()));
    std::filesystem::create_directories(dir_);
  }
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
