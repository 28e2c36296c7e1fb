#include "core/distributed/distributed_pipeline.hpp"

#include <algorithm>
#include <cfloat>
#include <climits>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>

#include <glm/geometric.hpp>
#include <mpi.h>
#include <nlohmann/json.hpp>

#include "core/config.hpp"
#include "core/distributed/mesh_partition.hpp"
#include "core/distributed/mpi_session.hpp"
#include "core/error.hpp"
#include "core/pipeline/image_stage.hpp"
#include "core/pipeline/pipeline.hpp"
#include "core/pipeline/provenance.hpp"
#include "core/projector.hpp"
#include "core/vulkan/vulkan_context.hpp"

namespace strata {

namespace {

using json = nlohmann::json;

// Per rank, per frame: wall seconds of each step and when it ended (seconds since the common start).
// Plain doubles (value-initialised to zero), so that frames travel to compositor 0 as a double array.
struct FrameTimes {
  double project, pack, exchange, build, upload, sort, composite, assemble, write;
  double project_end, exchange_start, exchange_end, composite_end;
};
constexpr int kTimeFields = sizeof(FrameTimes) / sizeof(double);

// The camera of frame f: the configured one turned about its up axis by f·orbit degrees around its target.
Camera orbit(const Camera& c, int frame, double degrees) {
  if (degrees == 0.0 || frame == 0) return c;
  const double a = degrees * frame * 3.14159265358979323846 / 180.0;
  auto turn = [&](const glm::dvec3& v) {
    const glm::dvec3 k = c.up;
    return v * std::cos(a) + glm::cross(k, v) * std::sin(a) + k * glm::dot(k, v) * (1.0 - std::cos(a));
  };
  Camera o = c;
  o.direction = glm::normalize(turn(c.direction));
  o.right = glm::normalize(glm::cross(o.direction, c.up));
  o.up = glm::cross(o.right, o.direction);
  return o;
}

[[noreturn]] void abort_run(int rank, const char* role, const std::string& message) {
  std::fprintf(stderr, "strata: error: rank %d (%s): %s\n", rank, role, message.c_str());
  std::fflush(stderr);
  MPI_Abort(MPI_COMM_WORLD, 1);
  std::abort();
}

struct Roles {
  int n = 1, p = 1, world = 1, rank = 0;
  bool projector = false, compositor = false;
  int projector_index = -1, compositor_index = -1;
  int compositor_rank(int c) const { return world == 1 ? 0 : n + c; }
};

}  // namespace

int run_distributed(const Scene& scene, const std::filesystem::path& prefix, MpiSession& mpi) {
  const ParallelConfig& cfg = scene.parallel;
  Roles roles;
  roles.n = cfg.projectors, roles.p = cfg.compositors, roles.world = mpi.size(), roles.rank = mpi.rank();
  if (!(roles.n + roles.p == roles.world || (roles.world == 1 && roles.n == 1 && roles.p == 1))) {
    if (mpi.rank() == 0)
      std::fprintf(stderr,
                   "strata: error: %d projectors + %d compositors need %d MPI ranks, and this run has %d "
                   "(mpirun -np %d, or one process for 1 + 1)\n",
                   roles.n, roles.p, roles.n + roles.p, roles.world, roles.n + roles.p);
    return 1;
  }
  roles.projector = roles.world == 1 || roles.rank < roles.n;
  roles.compositor = roles.world == 1 || roles.rank >= roles.n;
  roles.projector_index = roles.projector ? (roles.world == 1 ? 0 : roles.rank) : -1;
  roles.compositor_index = roles.compositor ? (roles.world == 1 ? 0 : roles.rank - roles.n) : -1;
  const char* role = roles.projector && roles.compositor ? "projector and compositor" : roles.projector ? "projector" : "compositor";
  auto injected = [&](const char* stage) {
    if (cfg.fail_rank == roles.rank && cfg.fail_stage == stage)
      throw Error(std::string("injected failure at stage '") + stage + "' (parallel.fail_rank)");
  };

  // Startup: every rank reaches each check, so a failure is reported once and everyone exits cleanly.
  Mesh part;
  MeshFileInfo info;
  std::string error;
  try {
    injected("load");
    if (roles.projector)
      part = load_mesh_part(scene.mesh, parse_partition(cfg.partition), roles.projector_index, roles.n, scene.seed, &info);
  } catch (const std::exception& e) {
    error = e.what();
  }
  int failing = 0;
  std::string first = first_error(!error.empty(), error, &failing);
  if (!first.empty()) {
    if (roles.rank == failing) std::fprintf(stderr, "strata: error: rank %d (%s): %s\n", failing, role, first.c_str());
    return 1;
  }

  // Global quantities over the whole mesh, never one part: bounds (the fitted camera), scalar range (the
  // default transfer function), cell count.
  const MeshStats local = compute_stats(part, false);
  const bool has = roles.projector && !part.tets.empty();
  double lo[4] = {has ? local.bounds_min.x : DBL_MAX, has ? local.bounds_min.y : DBL_MAX, has ? local.bounds_min.z : DBL_MAX,
                  has ? double(local.scalar_min) : DBL_MAX};
  double hi[5] = {has ? local.bounds_max.x : -DBL_MAX, has ? local.bounds_max.y : -DBL_MAX, has ? local.bounds_max.z : -DBL_MAX,
                  has ? double(local.scalar_max) : -DBL_MAX, local.max_edge};
  double glo[4], ghi[5];
  MPI_Allreduce(lo, glo, 4, MPI_DOUBLE, MPI_MIN, MPI_COMM_WORLD);
  MPI_Allreduce(hi, ghi, 5, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
  unsigned long long cells = roles.projector ? part.tets.size() : 0, total_cells = 0;
  MPI_Allreduce(&cells, &total_cells, 1, MPI_UNSIGNED_LONG_LONG, MPI_SUM, MPI_COMM_WORLD);
  MeshStats global;
  global.bounds_min = {glo[0], glo[1], glo[2]};
  global.bounds_max = {ghi[0], ghi[1], ghi[2]};
  global.scalar_min = static_cast<float>(glo[3]);
  global.scalar_max = static_cast<float>(ghi[3]);
  global.max_edge = ghi[4];
  global.tetrahedra = total_cells;

  Camera camera;
  std::unique_ptr<TransferFunction> tf;
  TileLayout layout;
  ModuleInstance<Projector> projector;
  std::unique_ptr<VulkanContext> vulkan;
  std::unique_ptr<ImageStage> stage;
  try {
    if (total_cells == 0) throw Error("the mesh has no cells");
    camera = make_camera(scene.camera, scene.width, scene.height, global);
    tf = std::make_unique<TransferFunction>(scene_transfer_function(scene, global));
    layout = TileLayout(scene.width, scene.height, scene.tiles_x, scene.tiles_y, roles.p, scene.seed);
    if (roles.projector)
      projector = create_module<Projector>(scene.projector.name, scene.projector.params, scene.projector.where, nullptr);
    if (roles.compositor) {
      if (scene_needs_vulkan(scene)) vulkan = std::make_unique<VulkanContext>(VulkanContext::Options{scene.device, scene.validation, {}, {}});
      stage = std::make_unique<ImageStage>(scene, vulkan.get());
    }
  } catch (const std::exception& e) {
    error = e.what();
  }
  first = first_error(!error.empty(), error, &failing);
  if (!first.empty()) {
    if (roles.rank == failing) std::fprintf(stderr, "strata: error: rank %d (%s): %s\n", failing, role, first.c_str());
    return 1;
  }

  // Compositors among themselves, for assembly on compositor 0.
  MPI_Comm comp_comm;
  MPI_Comm_split(MPI_COMM_WORLD, roles.compositor ? 0 : MPI_UNDEFINED, roles.rank, &comp_comm);
  MPI_Datatype segment_type;
  MPI_Type_contiguous(4, MPI_FLOAT, &segment_type);
  MPI_Type_commit(&segment_type);

  // Each compositor's tiles, and their pixels in list order.
  std::vector<std::vector<int>> tiles_of(roles.p);
  for (int c = 0; c < roles.p; ++c) tiles_of[c] = layout.tiles_of(c);
  auto pixels_of = [&](int c) {
    std::size_t n = 0;
    for (int t : tiles_of[c]) n += layout.tile(t).pixels();
    return n;
  };

  const int warmup = scene.warmup, frames = cfg.frames;
  std::vector<FrameTimes> times(static_cast<std::size_t>(warmup + frames), FrameTimes{});
  std::vector<json> frame_stats(times.size());
  MPI_Barrier(MPI_COMM_WORLD);
  const double t0 = MPI_Wtime();
  const auto now = [&] { return MPI_Wtime() - t0; };
  for (int f = 0; f < warmup + frames; ++f) {
    FrameTimes& ft = times[f];
    const int view = std::max(0, f - warmup);
    const Camera cam = orbit(camera, view, cfg.orbit);
    // Projection, then the lists of each compositor's tiles: counts per pixel and the segments.
    std::vector<int> send_counts(roles.world, 0), send_segs(roles.world, 0), send_count_displ(roles.world, 0),
        send_seg_displ(roles.world, 0);
    std::vector<uint32_t> count_buf;
    std::vector<Segment> seg_buf;
    // One process playing both roles composites its own lists as they are: nothing to exchange.
    const bool alone = roles.world == 1;
    SegmentLists own;
    if (roles.projector) {
      try {
        double s = now();
        injected("project");
        SegmentLists lists = projector->project(part, cam, layout);
        ft.project = now() - s;
        ft.project_end = now();
        s = now();
        for (int c = 0; c < roles.p && !alone; ++c) {
          const int dest = roles.compositor_rank(c);
          send_count_displ[dest] = static_cast<int>(count_buf.size());
          send_seg_displ[dest] = static_cast<int>(seg_buf.size());
          for (int t : tiles_of[c]) {
            for (std::size_t k = layout.tile_begin(t); k < layout.tile_end(t); ++k) count_buf.push_back(static_cast<uint32_t>(lists.list_size(k)));
            const uint64_t a = lists.offsets[layout.tile_begin(t)], b = lists.offsets[layout.tile_end(t)];
            if (seg_buf.size() + (b - a) > static_cast<std::size_t>(INT_MAX))
              throw Error("a compositor's share of one projection rank exceeds 2^31 segments; use more compositors or ranks");
            seg_buf.insert(seg_buf.end(), lists.segments.begin() + a, lists.segments.begin() + b);
          }
          send_counts[dest] = static_cast<int>(count_buf.size()) - send_count_displ[dest];
          send_segs[dest] = static_cast<int>(seg_buf.size()) - send_seg_displ[dest];
        }
        ft.pack = now() - s;
        if (alone) own = std::move(lists);
        else projector->recycle(std::move(lists));
      } catch (const std::exception& e) {
        abort_run(roles.rank, role, e.what());
      }
    }
    // The exchange: the only point where projection and compositing ranks meet.
    ft.exchange_start = now();
    std::vector<int> recv_counts(roles.world, 0), recv_count_displ(roles.world, 0), recv_segs(roles.world, 0),
        recv_seg_displ(roles.world, 0);
    if (roles.compositor && !alone)
      for (int p = 0; p < roles.n; ++p) recv_counts[p] = static_cast<int>(pixels_of(roles.compositor_index));
    for (int r = 1; r < roles.world; ++r) recv_count_displ[r] = recv_count_displ[r - 1] + recv_counts[r - 1];
    std::vector<uint32_t> counts_in(static_cast<std::size_t>(recv_count_displ.back() + recv_counts.back()));
    MPI_Alltoallv(count_buf.data(), send_counts.data(), send_count_displ.data(), MPI_UINT32_T, counts_in.data(), recv_counts.data(),
                  recv_count_displ.data(), MPI_UINT32_T, MPI_COMM_WORLD);
    for (int r = 0; r < roles.world; ++r) {
      uint64_t n = 0;
      for (int k = 0; k < recv_counts[r]; ++k) n += counts_in[recv_count_displ[r] + k];
      if (n > static_cast<uint64_t>(INT_MAX)) abort_run(roles.rank, role, "a projection rank's share exceeds 2^31 segments");
      recv_segs[r] = static_cast<int>(n);
      if (r > 0) recv_seg_displ[r] = recv_seg_displ[r - 1] + recv_segs[r - 1];
    }
    std::vector<Segment> segs_in(static_cast<std::size_t>(recv_seg_displ.back()) + recv_segs.back());
    MPI_Alltoallv(seg_buf.data(), send_segs.data(), send_seg_displ.data(), segment_type, segs_in.data(), recv_segs.data(),
                  recv_seg_displ.data(), segment_type, MPI_COMM_WORLD);
    ft.exchange_end = now();
    ft.exchange = ft.exchange_end - ft.exchange_start;
    count_buf = {};
    seg_buf = {};
    if (!roles.compositor) continue;

    try {
      injected("composite");
      // Each pixel's list: the N projection ranks' lists, in rank order.
      double s = now();
      std::vector<uint32_t> totals(alone ? 0 : layout.pixel_count(), 0);
      const int c = roles.compositor_index;
      for (int p = 0; p < roles.n && !alone; ++p) {
        const int src = roles.world == 1 ? 0 : p;
        std::size_t k = recv_count_displ[src];
        for (int t : tiles_of[c])
          for (std::size_t list = layout.tile_begin(t); list < layout.tile_end(t); ++list) totals[list] += counts_in[k++];
      }
      SegmentLists lists;
      if (alone) lists = std::move(own);
      else lists.allocate(layout, totals);
      std::vector<uint64_t> cursor;
      if (!alone) cursor.assign(lists.offsets.begin(), lists.offsets.end() - 1);
      for (int p = 0; p < roles.n && !alone; ++p) {
        const int src = roles.world == 1 ? 0 : p;
        std::size_t k = recv_count_displ[src];
        const Segment* in = segs_in.data() + recv_seg_displ[src];
        for (int t : tiles_of[c])
          for (std::size_t list = layout.tile_begin(t); list < layout.tile_end(t); ++list) {
            const uint32_t n = counts_in[k++];
            std::copy(in, in + n, lists.segments.begin() + cursor[list]);
            cursor[list] += n;
            in += n;
          }
      }
      segs_in = {};
      ft.build = now() - s;
      PhaseTimes ph;
      std::size_t batches = 0;
      const std::vector<glm::vec4> rgba = stage->run(lists, *tf, ph, batches);
      ft.upload = ph.upload, ft.sort = ph.sort, ft.composite = ph.composite;
      ft.composite_end = now();
      const ListStats ls = list_stats(lists);
      frame_stats[f] = {{"segments", ls.segments}, {"covered_pixels", ls.covered_pixels}, {"longest_list", ls.longest_list},
                        {"inversions", count_inversions(lists)}, {"batches", batches}};
      if (alone) projector->recycle(std::move(lists));

      // Assembly: every compositor's tiles to compositor 0.
      s = now();
      std::vector<glm::vec4> mine;
      for (int t : tiles_of[c]) mine.insert(mine.end(), rgba.begin() + layout.tile_begin(t), rgba.begin() + layout.tile_end(t));
      std::vector<int> sizes(roles.p), displs(roles.p, 0);
      for (int k = 0; k < roles.p; ++k) sizes[k] = static_cast<int>(pixels_of(k) * 4);
      for (int k = 1; k < roles.p; ++k) displs[k] = displs[k - 1] + sizes[k - 1];
      std::vector<glm::vec4> all(c == 0 ? layout.pixel_count() : 0);
      MPI_Gatherv(mine.data(), static_cast<int>(mine.size() * 4), MPI_FLOAT, all.data(), sizes.data(), displs.data(), MPI_FLOAT, 0,
                  comp_comm);
      if (c == 0) {
        std::vector<glm::vec4> ordered(layout.pixel_count());
        for (int k = 0; k < roles.p; ++k) {
          std::size_t at = displs[k] / 4;
          for (int t : tiles_of[k])
            for (std::size_t list = layout.tile_begin(t); list < layout.tile_end(t); ++list) ordered[list] = all[at++];
        }
        ft.assemble = now() - s;
        if (f >= warmup) {
          s = now();
          const Image image = assemble_image(layout, ordered);
          const std::string name = frames == 1 ? prefix.string() : prefix.string() + "_" + std::to_string(view);
          if (prefix.has_parent_path()) std::filesystem::create_directories(prefix.parent_path());
          write_exr(name + ".exr", image);
          write_png(name + ".png", image, scene.background);
          ft.write = now() - s;
        }
      } else {
        ft.assemble = now() - s;
      }
    } catch (const std::exception& e) {
      abort_run(roles.rank, role, e.what());
    }
  }

  // Timings and statistics of every rank to compositor 0, which writes the run record.
  const int root = roles.compositor_rank(0);
  std::vector<double> mine(times.size() * kTimeFields);
  std::memcpy(mine.data(), times.data(), mine.size() * sizeof(double));
  std::vector<double> every(roles.rank == root ? mine.size() * roles.world : 0);
  MPI_Gather(mine.data(), static_cast<int>(mine.size()), MPI_DOUBLE, every.data(), static_cast<int>(mine.size()), MPI_DOUBLE, root,
             MPI_COMM_WORLD);
  // Frame statistics summed (maximum for the longest list) over compositors.
  std::vector<unsigned long long> st(times.size() * 4, 0), st_sum(st.size(), 0), st_max(st.size(), 0);
  for (std::size_t f = 0; f < times.size(); ++f)
    if (!frame_stats[f].is_null()) {
      st[f * 4 + 0] = frame_stats[f]["segments"];
      st[f * 4 + 1] = frame_stats[f]["covered_pixels"];
      st[f * 4 + 2] = frame_stats[f]["longest_list"];
      st[f * 4 + 3] = frame_stats[f]["inversions"];
    }
  MPI_Reduce(st.data(), st_sum.data(), static_cast<int>(st.size()), MPI_UNSIGNED_LONG_LONG, MPI_SUM, root, MPI_COMM_WORLD);
  MPI_Reduce(st.data(), st_max.data(), static_cast<int>(st.size()), MPI_UNSIGNED_LONG_LONG, MPI_MAX, root, MPI_COMM_WORLD);
  if (roles.rank == root) {
    json ranks = json::array();
    for (int r = 0; r < roles.world; ++r) {
      json fr = json::array();
      for (std::size_t f = 0; f < times.size(); ++f) {
        FrameTimes t{};
        std::memcpy(&t, every.data() + (static_cast<std::size_t>(r) * times.size() + f) * kTimeFields, sizeof t);
        fr.push_back({{"frame", static_cast<int>(f) - warmup}, {"project", t.project}, {"pack", t.pack}, {"exchange", t.exchange},
                      {"build", t.build}, {"upload", t.upload}, {"sort", t.sort}, {"composite", t.composite},
                      {"assemble", t.assemble}, {"write", t.write}, {"project_end", t.project_end},
                      {"exchange_start", t.exchange_start}, {"exchange_end", t.exchange_end}, {"composite_end", t.composite_end}});
      }
      const bool is_proj = roles.world == 1 || r < roles.n;
      const bool is_comp = roles.world == 1 || r >= roles.n;
      ranks.push_back({{"rank", r}, {"role", is_proj && is_comp ? "both" : is_proj ? "projector" : "compositor"}, {"frames", fr}});
    }
    // The DESIGN.md phases of the last frame: the slowest rank of each role.
    const std::size_t last = times.size() - 1;
    PhaseTimes ph;
    for (int r = 0; r < roles.world; ++r) {
      FrameTimes t{};
      std::memcpy(&t, every.data() + (static_cast<std::size_t>(r) * times.size() + last) * kTimeFields, sizeof t);
      ph.project = std::max(ph.project, t.project);
      ph.upload = std::max(ph.upload, t.upload);
      ph.sort = std::max(ph.sort, t.sort);
      ph.composite = std::max(ph.composite, t.composite);
      if (r == root) ph.assemble = t.assemble + t.write;
    }
    double warm = 0.0;
    if (warmup > 0) warm = times[warmup - 1].composite_end;
    json rec;
    rec["scene"] = toml_to_json(scene.table);
    auto module = [](const std::string& name, const toml::table& params) { return json{{"name", name}, {"params", toml_to_json(params)}}; };
    rec["modules"] = {{"projector", module(scene.projector.name, scene.projector.params)},
                      {"sorter", {{"name", stage->sorter().name}, {"params", stage->sorter().params.to_json()}}},
                      {"compositor", {{"name", stage->compositor().name}, {"params", stage->compositor().params.to_json()}}}};
    rec["stats"] = {{"tets", total_cells}, {"segments", st_sum[last * 4]}, {"covered_pixels", st_sum[last * 4 + 1]},
                    {"longest_list", st_max[last * 4 + 2]}, {"inversions", st_sum[last * 4 + 3]}};
    rec["phases"] = {{"project", ph.project}, {"upload", ph.upload}, {"sort", ph.sort}, {"composite", ph.composite},
                     {"assemble", ph.assemble}};
    rec["warmup"] = warmup;
    rec["warmup_s"] = warm;
    rec[stage->sorter().name] = stage->sorter()->report();
    rec[stage->compositor().name] = stage->compositor()->report();
    json per_frame = json::array();
    for (int f = warmup; f < warmup + frames; ++f)
      per_frame.push_back({{"frame", f - warmup}, {"segments", st_sum[f * 4]}, {"longest_list", st_max[f * 4 + 2]}});
    rec["parallel"] = {{"projectors", roles.n}, {"compositors", roles.p}, {"world", roles.world}, {"partition", cfg.partition},
                       {"frames", frames}, {"orbit", cfg.orbit}, {"ranks", ranks}, {"frame_stats", per_frame},
                       {"tets_per_s", ph.project > 0 ? total_cells / ph.project : 0.0}};
    json prov = provenance();
    prov["vulkan_device"] = vulkan ? vulkan->describe() : json(nullptr);
    prov["seeds"] = {{"render", scene.seed}, {"mesh", scene.mesh.generate.empty() ? 0 : scene.mesh.lattice.seed}};
    rec["provenance"] = prov;
    std::ofstream(prefix.string() + ".json") << rec.dump(2) << "\n";
    std::printf("%d projectors, %d compositors, %d frame(s): last frame project %.4f s, sort %.4f s, composite %.4f s, "
                "assemble %.4f s; %llu segments\n",
                roles.n, roles.p, frames, ph.project, ph.sort, ph.composite, ph.assemble, st_sum[last * 4]);
  }
  MPI_Type_free(&segment_type);
  if (comp_comm != MPI_COMM_NULL) MPI_Comm_free(&comp_comm);
  return 0;
}

}  // namespace strata
