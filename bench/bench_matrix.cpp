#include "bench/bench_matrix.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <toml++/toml.h>

#include "core/config.hpp"
#include "core/error.hpp"

namespace strata::bench {

namespace {

std::vector<std::string> strings(const toml::node* n, const std::string& what) {
  std::vector<std::string> out;
  if (!n) return out;
  const toml::array* a = n->as_array();
  if (!a) throw Error(what + " must be an array of strings");
  for (const auto& v : *a) {
    auto s = v.value_exact<std::string>();
    if (!s) throw Error(what + " must be an array of strings");
    out.push_back(*s);
  }
  return out;
}

std::string text(const toml::table& t, const char* key, const std::string& what) {
  auto s = t[key].value_exact<std::string>();
  if (!s) throw Error(what + "." + key + " must be a string");
  return *s;
}

// A TOML value written back as it would be typed after --set key=.
std::string value_text(const toml::node& n) {
  if (auto s = n.value_exact<std::string>()) return *s;
  std::ostringstream o;
  n.visit([&](const auto& v) { o << v; });
  return o.str();
}

}  // namespace

Matrix load_matrix(const std::filesystem::path& file) {
  Matrix m;
  m.file = file;
  const toml::table root = load_toml(file);
  const std::string where = file.string();
  try {
    check_keys(root, where, {"repetitions", "warmup", "keep_images", "scenes", "methods", "sweeps"});
    if (const toml::node* n = root.get("keep_images")) {
      auto v = n->value_exact<bool>();
      if (!v) throw Error("keep_images must be true or false");
      m.keep_images = *v;
    }
    if (const toml::node* n = root.get("repetitions")) {
      auto v = n->value_exact<int64_t>();
      if (!v || *v < 1 || *v > 100) throw Error("repetitions must be an integer in 1..100");
      m.repetitions = static_cast<int>(*v);
    }
    if (const toml::node* n = root.get("warmup")) {
      auto v = n->value_exact<int64_t>();
      if (!v || *v < 0 || *v > 100) throw Error("warmup must be an integer in 0..100");
      m.warmup = static_cast<int>(*v);
    }
    const toml::array* scenes = root["scenes"].as_array();
    if (!scenes || scenes->empty()) throw Error("needs at least one [[scenes]] entry");
    for (std::size_t i = 0; i < scenes->size(); ++i) {
      const std::string w = "scenes[" + std::to_string(i) + "]";
      const toml::table* t = scenes->get(i)->as_table();
      if (!t) throw Error(w + " must be a table");
      check_keys(*t, w, {"name", "file", "set", "repetitions", "orbit"});
      SceneSpec s{text(*t, "name", w), file.parent_path() / text(*t, "file", w), strings(t->get("set"), w + ".set")};
      if (const toml::node* n = t->get("repetitions")) {
        auto v = n->value_exact<int64_t>();
        if (!v || *v < 1 || *v > 100) throw Error(w + ".repetitions must be an integer in 1..100");
        s.repetitions = static_cast<int>(*v);
      }
      if (const toml::node* n = t->get("orbit")) {
        const auto d = n->value<double>();
        if (!d || !(std::abs(*d) <= 360.0)) throw Error(w + ".orbit must be a number of degrees in -360..360");
        s.orbit = *d;
      }
      for (const auto& other : m.scenes)
        if (other.name == s.name) throw Error(w + ": scene name '" + s.name + "' is used twice");
      m.scenes.push_back(std::move(s));
    }
    auto scene_subset = [&](const toml::table& t, const std::string& w) {
      std::vector<std::string> names = strings(t.get("scenes"), w + ".scenes");
      for (const auto& n : names) {
        bool found = false;
        for (const auto& s : m.scenes) found |= s.name == n;
        if (!found) throw Error(w + ".scenes names '" + n + "', which is not a scene of this matrix");
      }
      return names;
    };
    auto add = [&](const std::string& method, const std::string& group, const std::vector<std::string>& sets,
                   const std::vector<std::string>& only, const std::string& key, const std::string& value) {
      for (const auto& s : m.scenes) {
        if (!only.empty() && std::find(only.begin(), only.end(), s.name) == only.end()) continue;
        RunSpec r;
        r.scene = s.name, r.method = method, r.group = group, r.key = key, r.value = value;
        r.id = s.name + " | " + method + (key.empty() ? "" : " = " + value);
        r.sets = s.sets;
        r.repetitions = s.repetitions ? s.repetitions : m.repetitions;
        r.orbit = s.orbit;
        r.sets.insert(r.sets.end(), sets.begin(), sets.end());
        if (!key.empty()) r.sets.push_back(key + "=" + value);
        m.runs.push_back(std::move(r));
      }
    };
    if (const toml::array* methods = root["methods"].as_array())
      for (std::size_t i = 0; i < methods->size(); ++i) {
        const std::string w = "methods[" + std::to_string(i) + "]";
        const toml::table* t = methods->get(i)->as_table();
        if (!t) throw Error(w + " must be a table");
        check_keys(*t, w, {"name", "set", "scenes"});
        add(text(*t, "name", w), "method", strings(t->get("set"), w + ".set"), scene_subset(*t, w), "", "");
      }
    if (const toml::array* sweeps = root["sweeps"].as_array())
      for (std::size_t i = 0; i < sweeps->size(); ++i) {
        const std::string w = "sweeps[" + std::to_string(i) + "]";
        const toml::table* t = sweeps->get(i)->as_table();
        if (!t) throw Error(w + " must be a table");
        check_keys(*t, w, {"name", "set", "key", "values", "scenes"});
        const toml::array* values = (*t)["values"].as_array();
        if (!values || values->empty()) throw Error(w + ".values must be a non-empty array");
        const std::string name = text(*t, "name", w);
        for (const auto& v : *values) add(name, name, strings(t->get("set"), w + ".set"), scene_subset(*t, w), text(*t, "key", w), value_text(v));
      }
    if (m.runs.empty()) throw Error("expands to no runs: add [[methods]] or [[sweeps]]");
    for (std::size_t i = 0; i < m.runs.size(); ++i)
      for (std::size_t j = i + 1; j < m.runs.size(); ++j)
        if (m.runs[i].id == m.runs[j].id) throw Error("two entries expand to the same run '" + m.runs[i].id + "'");
  } catch (const Error& e) {
    if (std::string(e.what()).rfind(where, 0) == 0) throw;
    throw Error(where + ": " + e.what());
  }
  return m;
}

}  // namespace strata::bench
