#pragma once
// A benchmark matrix (MATRIX.toml): scenes × methods, methods given one by one or as sweeps of one key.
//
//   repetitions = 3            # timed runs per entry (median and spread reported)
//   warmup = 1                 # untimed runs before them
//   keep_images = false        # also write each entry's EXR under images/
//   [[scenes]]                 name, file (relative to the matrix), set = ["key=value", ...],
//                              repetitions (optional: this scene's, for scenes too slow for the matrix's),
//                              orbit (optional: degrees the camera turns each frame, warm-up frames too,
//                              ending on the scene's own view, so that no frame reuses the last one's work)
//   [[methods]]                name, set
//   [[sweeps]]                 name, set, key, values = [...], scenes = [...] (optional subset)
#include <filesystem>
#include <string>
#include <vector>

namespace strata::bench {

struct SceneSpec {
  std::string name;
  std::filesystem::path file;
  std::vector<std::string> sets;
  int repetitions = 0;  // 0: the matrix's
  double orbit = 0.0;   // degrees a frame
};

// One entry of the expanded matrix.
struct RunSpec {
  std::string id;      // "scene | method" (with " = value" for a sweep)
  std::string scene;   // SceneSpec name
  std::string method;  // the method's or sweep's name
  std::string group;   // "method" or the sweep's name, for charts
  std::string key, value;  // the swept key and its value (empty for plain methods)
  std::vector<std::string> sets;  // the scene's sets, then the method's
  int repetitions = 3;
  double orbit = 0.0;
};

struct Matrix {
  std::filesystem::path file;
  int repetitions = 3, warmup = 1;
  bool keep_images = false;
  std::vector<SceneSpec> scenes;
  std::vector<RunSpec> runs;
};

// Reads and expands a matrix; throws Error naming the file and the problem.
Matrix load_matrix(const std::filesystem::path& file);

}  // namespace strata::bench
