#include "core/scene.hpp"

#include "core/auto_modules.hpp"
#include "core/config.hpp"
#include "core/error.hpp"

namespace strata {

namespace {

double number(const toml::node& n, const std::string& what) {
  if (auto d = n.value_exact<double>()) return *d;
  if (auto i = n.value_exact<int64_t>()) return static_cast<double>(*i);
  throw Error(what + " must be a number");
}

int64_t integer(const toml::node& n, const std::string& what) {
  if (auto i = n.value_exact<int64_t>()) return *i;
  throw Error(what + " must be an integer");
}

std::string text(const toml::node& n, const std::string& what) {
  if (auto s = n.value_exact<std::string>()) return *s;
  throw Error(what + " must be a string");
}

std::vector<double> numbers(const toml::node& n, const std::string& what, std::size_t count) {
  const toml::array* a = n.as_array();
  if (!a || (count && a->size() != count))
    throw Error(what + " must be an array of " + (count ? std::to_string(count) + " " : "") + "numbers");
  std::vector<double> out;
  for (std::size_t i = 0; i < a->size(); ++i) out.push_back(number(*a->get(i), what + "[" + std::to_string(i) + "]"));
  return out;
}

glm::dvec3 vec3(const toml::node& n, const std::string& what) {
  auto v = numbers(n, what, 3);
  return {v[0], v[1], v[2]};
}

const toml::table& table_of(const toml::table& root, const std::string& key) {
  static const toml::table empty;
  const toml::node* n = root.get(key);
  if (!n) return empty;
  if (!n->is_table()) throw Error("[" + key + "] must be a table");
  return *n->as_table();
}

ModuleChoice module_choice(const toml::table& render, const std::string& key, const char* fallback) {
  ModuleChoice m;
  m.where = "render." + key;
  const toml::node* n = render.get(key);
  if (!n) {
    m.name = fallback;
    return m;
  }
  if (auto s = n->value_exact<std::string>()) {
    m.name = *s;
    return m;
  }
  const toml::table* t = n->as_table();
  if (!t) throw Error(m.where + " must be a module name or a table { name = \"...\", ... }");
  const toml::node* name = t->get("name");
  m.name = name ? text(*name, m.where + ".name") : fallback;
  for (const auto& [k, v] : *t)
    if (k.str() != "name") m.params.insert(k, v);
  return m;
}

void parse_mesh(const toml::table& t, const std::filesystem::path& base, MeshSource& mesh) {
  const toml::node* path = t.get("path");
  const toml::node* gen = t.get("generate");
  if (path && gen) throw Error("[mesh] takes either path or generate, not both");
  if (!path && !gen) throw Error("[mesh] needs path = \"file.vtk\" or generate = \"lattice\"");
  if (const toml::node* s = t.get("scalar")) mesh.scalar = text(*s, "mesh.scalar");
  if (path) {
    check_keys(t, "[mesh]", {"path", "scalar"});
    std::filesystem::path p = text(*path, "mesh.path");
    mesh.path = p.is_absolute() ? p : (base / p).lexically_normal();
    return;
  }
  mesh.generate = text(*gen, "mesh.generate");
  if (mesh.generate != "lattice") throw Error("mesh.generate = \"" + mesh.generate + "\" is unknown (valid: lattice)");
  check_keys(t, "[mesh] (generate = \"lattice\")", {"generate", "scalar", "cells", "box", "field", "variant", "jitter", "seed"});
  LatticeOptions& o = mesh.lattice;
  if (const toml::node* c = t.get("cells")) {
    if (c->is_array()) {
      auto v = numbers(*c, "mesh.cells", 3);
      for (int a = 0; a < 3; ++a) {
        const std::string what = "mesh.cells[" + std::to_string(a) + "]";
        const int64_t n = integer(*c->as_array()->get(a), what);
        if (n < 1 || n > (int64_t{1} << 30)) throw Error(what + " must lie in 1..2^30, got " + std::to_string(n));
        o.cells[a] = static_cast<int>(n);
      }
    } else {
      const int64_t n = integer(*c, "mesh.cells");
      if (n < 1 || n > 2048) throw Error("mesh.cells must lie in 1..2048, got " + std::to_string(n));
      o.cells = {static_cast<int>(n), static_cast<int>(n), static_cast<int>(n)};
    }
  }
  if (const toml::node* b = t.get("box")) {
    const toml::array* a = b->as_array();
    if (!a || a->size() != 2) throw Error("mesh.box must be [[xmin, ymin, zmin], [xmax, ymax, zmax]]");
    o.box_min = vec3(*a->get(0), "mesh.box[0]");
    o.box_max = vec3(*a->get(1), "mesh.box[1]");
  }
  if (const toml::node* f = t.get("field")) o.field = text(*f, "mesh.field");
  if (const toml::node* v = t.get("variant")) o.variant = text(*v, "mesh.variant");
  if (const toml::node* j = t.get("jitter")) o.jitter = number(*j, "mesh.jitter");
  if (const toml::node* s = t.get("seed")) o.seed = static_cast<uint64_t>(integer(*s, "mesh.seed"));
  if (!mesh.scalar.empty() && mesh.scalar != o.field)
    throw Error("mesh.scalar = \"" + mesh.scalar + "\": a generated lattice has only its field '" + o.field + "'");
}

std::vector<ControlPoint> control_points(const toml::node& n) {
  const toml::array* a = n.as_array();
  if (!a || a->empty()) throw Error("transfer_function.points must be a non-empty array of [s, r, g, b, tau]");
  std::vector<ControlPoint> pts;
  for (std::size_t i = 0; i < a->size(); ++i) {
    auto v = numbers(*a->get(i), "transfer_function.points[" + std::to_string(i) + "]", 5);
    pts.push_back({v[0], v[1], v[2], v[3], v[4]});
  }
  return pts;
}

}  // namespace

Scene parse_scene(toml::table table, const std::filesystem::path& base) {
  Scene s;
  check_keys(table, "the scene", {"mesh", "image", "camera", "transfer_function", "render", "parallel"});

  parse_mesh(table_of(table, "mesh"), base, s.mesh);

  const toml::table& image = table_of(table, "image");
  check_keys(image, "[image]", {"width", "height", "background"});
  if (const toml::node* w = image.get("width")) s.width = static_cast<int>(integer(*w, "image.width"));
  if (const toml::node* h = image.get("height")) s.height = static_cast<int>(integer(*h, "image.height"));
  if (s.width < 1 || s.height < 1 || s.width > 32768 || s.height > 32768)
    throw Error("image.width and image.height must lie in 1..32768");
  if (const toml::node* b = image.get("background")) s.background = vec3(*b, "image.background");

  const toml::table& camera = table_of(table, "camera");
  check_keys(camera, "[camera]", {"target", "direction", "up", "height"});
  if (const toml::node* n = camera.get("target")) s.camera.target = vec3(*n, "camera.target");
  if (const toml::node* n = camera.get("direction")) s.camera.direction = vec3(*n, "camera.direction");
  if (const toml::node* n = camera.get("up")) s.camera.up = vec3(*n, "camera.up");
  if (const toml::node* n = camera.get("height")) s.camera.height = number(*n, "camera.height");

  const toml::table& tf = table_of(table, "transfer_function");
  check_keys(tf, "[transfer_function]", {"range", "points"});
  if (const toml::node* n = tf.get("range")) {
    auto v = numbers(*n, "transfer_function.range", 2);
    s.tf_range = std::array<double, 2>{v[0], v[1]};
  }
  if (const toml::node* n = tf.get("points")) s.tf_points = control_points(*n);

  const toml::table& render = table_of(table, "render");
  check_keys(render, "[render]", {"projector", "sorter", "compositor", "tiles", "warmup", "seed", "device", "validation", "batch_segments",
                                   "memory", "device_budget", "lose_device_after", "overlap_uploads"});
  s.projector = module_choice(render, "projector", RenderDefaults::projector);
  s.sorter = module_choice(render, "sorter", RenderDefaults::sorter);
  s.compositor = module_choice(render, "compositor", RenderDefaults::compositor);
  if (const toml::node* n = render.get("tiles")) {
    const toml::array* a = n->as_array();
    if (!a || a->size() != 2) throw Error("render.tiles must be [nW, nH]");
    s.tiles_x = static_cast<int>(integer(*a->get(0), "render.tiles[0]"));
    s.tiles_y = static_cast<int>(integer(*a->get(1), "render.tiles[1]"));
    if (s.tiles_x < 1 || s.tiles_y < 1 || s.tiles_x > s.width || s.tiles_y > s.height)
      throw Error("render.tiles must lie between [1, 1] and the image size");
  }
  if (const toml::node* n = render.get("warmup")) {
    s.warmup = static_cast<int>(integer(*n, "render.warmup"));
    if (s.warmup < 0 || s.warmup > 100) throw Error("render.warmup must lie in 0..100");
  }
  if (const toml::node* n = render.get("seed")) s.seed = static_cast<uint64_t>(integer(*n, "render.seed"));
  if (const toml::node* n = render.get("device")) {
    if (auto i = n->value_exact<int64_t>()) s.device = std::to_string(*i);
    else s.device = text(*n, "render.device");
  }
  if (const toml::node* n = render.get("memory")) {
    s.memory = text(*n, "render.memory");
    if (s.memory != "auto" && s.memory != "mapped" && s.memory != "staged")
      throw Error("render.memory = \"" + s.memory + "\" is unknown (valid: auto, mapped, staged)");
  }
  if (const toml::node* n = render.get("device_budget")) {
    const int64_t v = integer(*n, "render.device_budget");
    if (v < 0 || v > (int64_t{1} << 30)) throw Error("render.device_budget must lie in 0..2^30 MiB (0: what the device's heap has)");
    s.device_budget_mib = static_cast<uint64_t>(v);
  }
  if (const toml::node* n = render.get("lose_device_after")) {
    const int64_t v = integer(*n, "render.lose_device_after");
    if (v < 0) throw Error("render.lose_device_after must be >= 0 (0: never)");
    s.lose_device_after = static_cast<uint64_t>(v);
  }
  if (const toml::node* n = render.get("batch_segments")) {
    const int64_t v = integer(*n, "render.batch_segments");
    if (v < 0) throw Error("render.batch_segments must be >= 0 (0: as many as the device can bind)");
    s.batch_segments = static_cast<uint64_t>(v);
  }
  if (const toml::node* n = render.get("overlap_uploads")) {
    auto b = n->value_exact<bool>();
    if (!b) throw Error("render.overlap_uploads must be true or false");
    s.overlap_uploads = *b;
  }
#ifndef NDEBUG
  s.validation = true;
#endif
  if (const toml::node* n = render.get("validation")) {
    auto b = n->value_exact<bool>();
    if (!b) throw Error("render.validation must be true or false");
    s.validation = *b;
  }

  if (const toml::node* pn = table.get("parallel")) {
    const toml::table* pt = pn->as_table();
    if (!pt) throw Error("[parallel] must be a table");
    check_keys(*pt, "[parallel]",
               {"projectors", "compositors", "partition", "frames", "orbit", "fail_rank", "fail_stage", "device", "part_segments"});
    ParallelConfig& c = s.parallel;
    c.present = true;
    if (const toml::node* n = pt->get("projectors")) c.projectors = static_cast<int>(integer(*n, "parallel.projectors"));
    if (const toml::node* n = pt->get("compositors")) c.compositors = static_cast<int>(integer(*n, "parallel.compositors"));
    if (c.projectors < 1 || c.compositors < 1 || c.projectors > 4096 || c.compositors > 4096)
      throw Error("parallel.projectors and parallel.compositors must lie in 1..4096");
    if (const toml::node* n = pt->get("partition")) c.partition = text(*n, "parallel.partition");
    if (c.partition != "contiguous" && c.partition != "random" && c.partition != "spatial")
      throw Error("parallel.partition = \"" + c.partition + "\" is unknown (valid: contiguous, random, spatial)");
    if (const toml::node* n = pt->get("frames")) c.frames = static_cast<int>(integer(*n, "parallel.frames"));
    if (c.frames < 1 || c.frames > 100000) throw Error("parallel.frames must lie in 1..100000");
    if (const toml::node* n = pt->get("orbit")) c.orbit = number(*n, "parallel.orbit");
    if (const toml::node* n = pt->get("fail_rank")) c.fail_rank = static_cast<int>(integer(*n, "parallel.fail_rank"));
    if (const toml::node* n = pt->get("fail_stage")) c.fail_stage = text(*n, "parallel.fail_stage");
    if (c.fail_stage != "load" && c.fail_stage != "project" && c.fail_stage != "exchange" && c.fail_stage != "composite")
      throw Error("parallel.fail_stage = \"" + c.fail_stage + "\" is unknown (valid: load, project, exchange, composite)");
    if (const toml::node* n = pt->get("device")) c.device = text(*n, "parallel.device");
    if (c.device != "local_rank" && c.device != "auto")
      throw Error("parallel.device = \"" + c.device + "\" is unknown (valid: local_rank, auto)");
    if (const toml::node* n = pt->get("part_segments")) {
      const int64_t v = integer(*n, "parallel.part_segments");
      if (v < 1 || v > INT32_MAX) throw Error("parallel.part_segments must lie in 1..2^31-1");
      c.part_segments = static_cast<uint64_t>(v);
    }
  }

  resolve_auto_modules(s);
  s.table = std::move(table);
  if (!s.mesh.path.empty()) s.table["mesh"].as_table()->insert_or_assign("path", s.mesh.path.string());
  return s;
}

Scene load_scene(const std::filesystem::path& file, const std::vector<std::string>& overrides) {
  toml::table table = load_toml(file);
  for (const auto& o : overrides) {
    // A mesh path typed on the command line means what the shell means by it.
    const auto eq = o.find('=');
    if (eq != std::string::npos && o.substr(0, eq) == "mesh.path") {
      const std::string p = o.substr(eq + 1);
      // A new file replaces a generator and all its keys; the choice of array stays.
      if (!table["mesh"].is_table()) table.insert_or_assign("mesh", toml::table{});
      if (auto* mesh = table["mesh"].as_table()) {
        toml::table kept;
        if (const toml::node* sc = mesh->get("scalar")) kept.insert("scalar", *sc);
        *mesh = std::move(kept);
      }
      toml::table& mesh = *table["mesh"].as_table();
      mesh.insert_or_assign("path", std::filesystem::absolute(p).lexically_normal().string());
      continue;
    }
    if (eq != std::string::npos && o.substr(0, eq) == "mesh.generate")
      if (auto* mesh = table["mesh"].as_table()) mesh->erase("path");
    apply_override(table, o);
  }
  return parse_scene(std::move(table), std::filesystem::absolute(file).parent_path());
}

}  // namespace strata
