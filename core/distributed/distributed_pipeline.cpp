#include "core/distributed/distributed_pipeline.hpp"

#include <algorithm>
#include <cfloat>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <memory>
#include <optional>

#include <mpi.h>
#include <nlohmann/json.hpp>

#include "core/distributed/mesh_partition.hpp"
#include "core/distributed/mpi_session.hpp"
#include "core/distributed/tile_exchange.hpp"
#include "core/error.hpp"
#include "core/pipeline/image_stage.hpp"
#include "core/pipeline/pipeline.hpp"
#include "core/pipeline/run_record.hpp"
#include "core/projector.hpp"
#include "core/vulkan/vulkan_context.hpp"

namespace strata {

namespace {

using json = nlohmann::json;

// The steps a rank spends on a frame (DESIGN.md "Run record", `ranks`).
enum Step { Project, Pack, Exchange, Build, Upload, Sort, Composite, Assemble, Write, kSteps };
constexpr const char* kStepNames[kSteps] = {"project", "pack", "exchange", "build", "upload", "sort", "composite", "assemble", "write"};

// Per rank, per frame: wall seconds of each step and when it ended (seconds since the common start; upload,
// sort and composite alternate batch by batch, so each ends when the image stage does). Plain doubles
// (value-initialised to zero), so that frames travel to compositor 0 as a double array.
struct FrameTimes {
  double seconds[kSteps], end[kSteps];
  void set(Step s, double secs, double at) { seconds[s] = secs, end[s] = at; }
};
constexpr int kTimeFields = sizeof(FrameTimes) / sizeof(double);

// Per frame, what compositor 0 sums (maximum for the longest list) over compositors for the run record.
struct FrameCounts {
  unsigned long long segments, covered_pixels, longest_list, inversions;
};
constexpr int kCountFields = sizeof(FrameCounts) / sizeof(unsigned long long);

[[noreturn]] void abort_run(int rank, const char* role, const std::string& message) {
  std::fprintf(stderr, "strata: error: rank %d (%s): %s\n", rank, role, message.c_str());
  std::fflush(stderr);
  MPI_Abort(MPI_COMM_WORLD, 1);
  std::abort();
}

// Which part this rank plays: ranks 0..N−1 project, N..N+P−1 composite; one process plays both.
struct Roles {
  int n = 1, p = 1, world = 1, rank = 0;
  bool projector = false, compositor = false;
  int projector_index = -1, compositor_index = -1;

  bool alone() const { return world == 1; }
  int compositor_rank(int c) const { return alone() ? 0 : n + c; }
  const char* name() const { return projector && compositor ? "projector and compositor" : projector ? "projector" : "compositor"; }
  static const char* name_of(int r, int n, int world) {
    const bool proj = world == 1 || r < n, comp = world == 1 || r >= n;
    return proj && comp ? "both" : proj ? "projector" : "compositor";
  }
};

// A startup stage every rank reaches together: false (after the lowest failing rank has printed its
// error, once) when any rank failed.
bool all_succeeded(const Roles& roles, const std::string& error) {
  int failing = 0;
  const std::string first = first_error(!error.empty(), error, &failing);
  if (first.empty()) return true;
  if (roles.rank == failing) std::fprintf(stderr, "strata: error: rank %d (%s): %s\n", failing, roles.name(), first.c_str());
  return false;
}

// Quantities over the whole mesh, never one part: bounds (the fitted camera), scalar range (the default
// transfer function), the longest edge and the cell count.
MeshStats global_stats(const Mesh& part, bool holds_part) {
  const MeshStats local = compute_stats(part, false);
  const bool has = holds_part && !part.tets.empty();
  double lo[4] = {has ? local.bounds_min.x : DBL_MAX, has ? local.bounds_min.y : DBL_MAX, has ? local.bounds_min.z : DBL_MAX,
                  has ? double(local.scalar_min) : DBL_MAX};
  double hi[5] = {has ? local.bounds_max.x : -DBL_MAX, has ? local.bounds_max.y : -DBL_MAX, has ? local.bounds_max.z : -DBL_MAX,
                  has ? double(local.scalar_max) : -DBL_MAX, local.max_edge};
  double glo[4], ghi[5];
  MPI_Allreduce(lo, glo, 4, MPI_DOUBLE, MPI_MIN, MPI_COMM_WORLD);
  MPI_Allreduce(hi, ghi, 5, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
  unsigned long long cells = holds_part ? part.tets.size() : 0, total_cells = 0;
  MPI_Allreduce(&cells, &total_cells, 1, MPI_UNSIGNED_LONG_LONG, MPI_SUM, MPI_COMM_WORLD);
  MeshStats global;
  global.bounds_min = {glo[0], glo[1], glo[2]};
  global.bounds_max = {ghi[0], ghi[1], ghi[2]};
  global.scalar_min = static_cast<float>(glo[3]);
  global.scalar_max = static_cast<float>(ghi[3]);
  global.max_edge = ghi[4];
  global.tetrahedra = total_cells;
  return global;
}

// A JSON value from rank `from` to rank `to` (the projector's record and the mesh's description travel
// from projection rank 0 to compositor 0 this way).
json send_json(const json& value, int from, int to, int rank) {
  if (from == to) return value;
  if (rank == from) {
    const std::string s = value.dump();
    MPI_Send(s.data(), static_cast<int>(s.size()), MPI_CHAR, to, 0, MPI_COMM_WORLD);
  } else if (rank == to) {
    MPI_Status status;
    MPI_Probe(from, 0, MPI_COMM_WORLD, &status);
    int length = 0;
    MPI_Get_count(&status, MPI_CHAR, &length);
    std::string s(static_cast<std::size_t>(length), '\0');
    MPI_Recv(s.data(), length, MPI_CHAR, from, 0, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    return json::parse(s);
  }
  return nullptr;
}

// One run of the N + P pipeline on one rank, step by step.
class DistributedRun {
 public:
  DistributedRun(const Scene& scene, const std::filesystem::path& prefix, const Roles& roles)
      : scene_(scene), cfg_(scene.parallel), prefix_(prefix), roles_(roles) {}

  int run() {
    if (!load() || !set_up()) return 1;
    MPI_Comm_split(MPI_COMM_WORLD, roles_.compositor ? 0 : MPI_UNDEFINED, roles_.rank, &comp_comm_);
    if (!roles_.alone()) exchange_ = std::make_unique<TileExchange>(layout_, roles_.n, roles_.p);
    const int frames = scene_.warmup + cfg_.frames;
    times_.assign(static_cast<std::size_t>(frames), FrameTimes{});
    counts_.assign(static_cast<std::size_t>(frames), FrameCounts{});
    MPI_Barrier(MPI_COMM_WORLD);
    t0_ = MPI_Wtime();
    for (int f = 0; f < frames; ++f) frame(f);
    write_record();
    exchange_.reset();
    if (comp_comm_ != MPI_COMM_NULL) MPI_Comm_free(&comp_comm_);
    return 0;
  }

 private:
  double now() const { return MPI_Wtime() - t0_; }
  void injected(const char* stage) const {
    if (cfg_.fail_rank == roles_.rank && cfg_.fail_stage == stage)
      throw Error(std::string("injected failure at stage '") + stage + "' (parallel.fail_rank)");
  }

  // Each projection rank its part of the mesh.
  bool load() {
    std::string error;
    try {
      injected("load");
      if (roles_.projector)
        part_ = load_mesh_part(scene_.mesh, parse_partition(cfg_.partition), roles_.projector_index, roles_.n, scene_.seed,
                               &mesh_info_);
    } catch (const std::exception& e) {
      error = e.what();
    }
    return all_succeeded(roles_, error);
  }

  // The camera, transfer function and tiles from the whole mesh; the modules of each role.
  bool set_up() {
    global_ = global_stats(part_, roles_.projector);
    std::string error;
    try {
      if (global_.tetrahedra == 0) throw Error("the mesh has no cells");
      camera_ = make_camera(scene_.camera, scene_.width, scene_.height, global_);
      tf_ = std::make_unique<TransferFunction>(scene_transfer_function(scene_, global_));
      layout_ = TileLayout(scene_.width, scene_.height, scene_.tiles_x, scene_.tiles_y, roles_.p, scene_.seed);
      if (roles_.projector)
        projector_ = create_module<Projector>(scene_.projector.name, scene_.projector.params, scene_.projector.where, nullptr);
      if (roles_.compositor) {
        if (scene_needs_vulkan(scene_))
          vulkan_ = std::make_unique<VulkanContext>(vulkan_options(scene_));
        stage_ = std::make_unique<ImageStage>(scene_, vulkan_.get());
      }
    } catch (const std::exception& e) {
      error = e.what();
    }
    return all_succeeded(roles_, error);
  }

  // Frame f: project and pack, exchange (the one point where projection and compositing ranks meet, so
  // projection ranks go on to frame f+1 while compositors work on f), rebuild, composite, assemble.
  void frame(int f) {
    FrameTimes& ft = times_[f];
    const int view = std::max(0, f - scene_.warmup);
    std::optional<SegmentLists> own;  // one process compositing its own lists: nothing to exchange
    if (roles_.projector) {
      try {
        double s = now();
        injected("project");
        SegmentLists lists = projector_->project(part_, orbit(camera_, view * cfg_.orbit), layout_);
        ft.set(Project, now() - s, now());
        s = now();
        if (roles_.alone()) {
          own = std::move(lists);
        } else {
          exchange_->pack(lists);
          projector_->recycle(std::move(lists));
        }
        ft.set(Pack, now() - s, now());
      } catch (const std::exception& e) {
        abort_run(roles_.rank, roles_.name(), e.what());
      }
    }
    const double exchange_start = now();
    if (!roles_.alone()) {
      try {
        exchange_->exchange(roles_.compositor_index);
      } catch (const std::exception& e) {
        abort_run(roles_.rank, roles_.name(), e.what());
      }
    }
    ft.set(Exchange, now() - exchange_start, now());
    if (!roles_.compositor) return;

    try {
      injected("composite");
      double s = now();
      SegmentLists lists = own ? std::move(*own) : exchange_->build(roles_.compositor_index);
      ft.set(Build, now() - s, now());
      PhaseTimes ph;
      std::size_t batches = 0;
      work_ = PhaseWork{};
      const std::vector<glm::vec4> rgba = stage_->run(lists, *tf_, ph, batches, &work_);
      const double stage_end = now();
      ft.set(Upload, ph.upload, stage_end), ft.set(Sort, ph.sort, stage_end), ft.set(Composite, ph.composite, stage_end);
      const ListStats ls = list_stats(lists);
      counts_[f] = {ls.segments, ls.covered_pixels, ls.longest_list, count_inversions(lists)};
      batches_ = batches;
      if (roles_.alone()) projector_->recycle(std::move(lists));
      assemble(f, view, rgba);
    } catch (const std::exception& e) {
      abort_run(roles_.rank, roles_.name(), e.what());
    }
  }

  // Every compositor's tiles to compositor 0, which writes the image of each timed frame.
  void assemble(int f, int view, const std::vector<glm::vec4>& rgba) {
    FrameTimes& ft = times_[f];
    const double s = now();
    const int c = roles_.compositor_index;
    auto tiles_of = [&](int k) { return roles_.alone() ? layout_.tiles_of(0) : exchange_->tiles_of(k); };
    auto pixels_of = [&](int k) { return roles_.alone() ? layout_.pixel_count() : exchange_->pixels_of(k); };
    std::vector<glm::vec4> mine;
    for (int t : tiles_of(c)) mine.insert(mine.end(), rgba.begin() + layout_.tile_begin(t), rgba.begin() + layout_.tile_end(t));
    std::vector<int> sizes(roles_.p), displs(roles_.p, 0);
    for (int k = 0; k < roles_.p; ++k) sizes[k] = static_cast<int>(pixels_of(k) * 4);
    for (int k = 1; k < roles_.p; ++k) displs[k] = displs[k - 1] + sizes[k - 1];
    std::vector<glm::vec4> all(c == 0 ? layout_.pixel_count() : 0);
    MPI_Gatherv(mine.data(), static_cast<int>(mine.size() * 4), MPI_FLOAT, all.data(), sizes.data(), displs.data(), MPI_FLOAT, 0,
                comp_comm_);
    if (c != 0) {
      ft.set(Assemble, now() - s, now());
      return;
    }
    std::vector<glm::vec4> ordered(layout_.pixel_count());
    for (int k = 0; k < roles_.p; ++k) {
      std::size_t at = displs[k] / 4;
      for (int t : tiles_of(k))
        for (std::size_t list = layout_.tile_begin(t); list < layout_.tile_end(t); ++list) ordered[list] = all[at++];
    }
    ft.set(Assemble, now() - s, now());
    if (f < scene_.warmup) return;
    const double w = now();
    const Image image = assemble_image(layout_, ordered);
    const std::string name = cfg_.frames == 1 ? prefix_.string() : prefix_.string() + "_" + std::to_string(view);
    if (prefix_.has_parent_path()) std::filesystem::create_directories(prefix_.parent_path());
    write_exr(name + ".exr", image);
    write_png(name + ".png", image, scene_.background);
    ft.set(Write, now() - w, now());
  }

  // Timings and counts of every rank, the projector's record and the mesh's description to compositor 0,
  // which writes the run record.
  void write_record() {
    const int root = roles_.compositor_rank(0);
    const std::size_t frames = times_.size();
    std::vector<double> mine(frames * kTimeFields);
    std::memcpy(mine.data(), times_.data(), mine.size() * sizeof(double));
    std::vector<double> every(roles_.rank == root ? mine.size() * roles_.world : 0);
    MPI_Gather(mine.data(), static_cast<int>(mine.size()), MPI_DOUBLE, every.data(), static_cast<int>(mine.size()), MPI_DOUBLE, root,
               MPI_COMM_WORLD);
    std::vector<FrameCounts> sum(frames), max(frames);
    MPI_Reduce(counts_.data(), sum.data(), static_cast<int>(frames * kCountFields), MPI_UNSIGNED_LONG_LONG, MPI_SUM, root,
               MPI_COMM_WORLD);
    MPI_Reduce(counts_.data(), max.data(), static_cast<int>(frames * kCountFields), MPI_UNSIGNED_LONG_LONG, MPI_MAX, root,
               MPI_COMM_WORLD);
    json projector_side;
    if (roles_.rank == 0)
      projector_side = {{"params", projector_.params.to_json()}, {"report", projector_->report()},
                        {"format", mesh_info_.format}, {"notes", mesh_info_.notes}, {"scalar", part_.scalar_name}};
    projector_side = send_json(projector_side, 0, root, roles_.rank);
    if (roles_.rank != root) return;

    auto times_of = [&](int r, std::size_t f) {
      FrameTimes t{};
      std::memcpy(&t, every.data() + (static_cast<std::size_t>(r) * frames + f) * kTimeFields, sizeof t);
      return t;
    };
    // Every step of every rank, each with the time it ended: a frame of an overlapped pipeline lasts from
    // one completion to the next, which no sum of these says.
    json ranks = json::array();
    for (int r = 0; r < roles_.world; ++r) {
      json fr = json::array();
      for (std::size_t f = 0; f < frames; ++f) {
        const FrameTimes t = times_of(r, f);
        json steps = {{"frame", static_cast<int>(f) - scene_.warmup}};
        for (int k = 0; k < kSteps; ++k) {
          steps[kStepNames[k]] = t.seconds[k];
          steps[std::string(kStepNames[k]) + "_end"] = t.end[k];
        }
        fr.push_back(steps);
      }
      ranks.push_back({{"rank", r}, {"role", Roles::name_of(r, roles_.n, roles_.world)}, {"frames", fr}});
    }
    // The DESIGN.md phases of the last frame: the slowest rank of each role.
    const std::size_t last = frames - 1;
    RunDescription run;
    for (int r = 0; r < roles_.world; ++r) {
      const FrameTimes t = times_of(r, last);
      run.phases.project = std::max(run.phases.project, t.seconds[Project]);
      run.phases.upload = std::max(run.phases.upload, t.seconds[Upload]);
      run.phases.sort = std::max(run.phases.sort, t.seconds[Sort]);
      run.phases.composite = std::max(run.phases.composite, t.seconds[Composite]);
      if (r == root) run.phases.assemble = t.seconds[Assemble] + t.seconds[Write];
    }
    run.scene = &scene_;
    run.projector = {scene_.projector.name, projector_side["params"], projector_side["report"]};
    run.sorter = module_record(stage_->sorter());
    run.compositor = module_record(stage_->compositor());
    run.sorter_bypassed = stage_->compositor()->sorts_lists();
    run.sorter_exact = stage_->sorter()->exact();
    run.stats = {global_.tetrahedra, sum[last].segments, sum[last].covered_pixels, max[last].longest_list, sum[last].inversions};
    run.warmup_seconds = scene_.warmup > 0 ? times_[scene_.warmup - 1].end[Assemble] : 0.0;
    run.batches = batches_;
    run.mesh_info.format = projector_side["format"].get<std::string>();
    run.mesh_info.notes = projector_side["notes"].get<std::vector<std::string>>();
    run.scalar_name = projector_side["scalar"].get<std::string>();
    run.camera = camera_;
    run.transfer_function = tf_.get();
    run.tiles_x = layout_.tiles_x(), run.tiles_y = layout_.tiles_y();
    run.vulkan_device = vulkan_ ? vulkan_->describe() : json(nullptr);
    // Compositor 0's device work in the last frame (the other compositors' is not gathered).
    if (vulkan_) run.work = work_record(*vulkan_, work_), run.work["rank"] = root;
    json rec = run_record(run);
    // The frame time of a sequence: the median wall time between successive timed frames' completion (their
    // image written) at this rank.
    if (cfg_.frames >= 2) {
      std::vector<double> gaps;
      for (std::size_t f = scene_.warmup + 1; f < frames; ++f) gaps.push_back(times_[f].end[Write] - times_[f - 1].end[Write]);
      std::sort(gaps.begin(), gaps.end());
      const std::size_t m = gaps.size() / 2;
      rec["period"] = gaps.size() % 2 ? gaps[m] : 0.5 * (gaps[m - 1] + gaps[m]);
    }
    rec["ranks"] = ranks;
    json per_frame = json::array();
    for (std::size_t f = scene_.warmup; f < frames; ++f)
      per_frame.push_back({{"frame", static_cast<int>(f) - scene_.warmup}, {"segments", sum[f].segments},
                           {"longest_list", max[f].longest_list}});
    rec["parallel"] = {{"projectors", roles_.n}, {"compositors", roles_.p}, {"world", roles_.world}, {"partition", cfg_.partition},
                       {"frames", cfg_.frames}, {"orbit", cfg_.orbit}, {"frame_stats", per_frame},
                       {"tets_per_s", rec.contains("period") ? json(global_.tetrahedra / rec["period"].get<double>()) : json(nullptr)}};
    std::ofstream(prefix_.string() + ".json") << rec.dump(2) << "\n";
    std::printf("%d projectors, %d compositors, %d frame(s): last frame project %.4f s, sort %.4f s, composite %.4f s, "
                "assemble %.4f s; %llu segments",
                roles_.n, roles_.p, cfg_.frames, run.phases.project, run.phases.sort, run.phases.composite, run.phases.assemble,
                sum[last].segments);
    if (rec.contains("period")) std::printf("; period %.4f s", rec["period"].get<double>());
    std::printf("\n");
  }

  const Scene& scene_;
  const ParallelConfig& cfg_;
  std::filesystem::path prefix_;
  Roles roles_;
  Mesh part_;
  MeshFileInfo mesh_info_;
  MeshStats global_;
  Camera camera_;
  std::unique_ptr<TransferFunction> tf_;
  TileLayout layout_;
  ModuleInstance<Projector> projector_;
  std::unique_ptr<VulkanContext> vulkan_;
  std::unique_ptr<ImageStage> stage_;
  std::unique_ptr<TileExchange> exchange_;
  MPI_Comm comp_comm_ = MPI_COMM_NULL;
  std::vector<FrameTimes> times_;
  std::vector<FrameCounts> counts_;
  std::size_t batches_ = 0;
  PhaseWork work_;
  double t0_ = 0.0;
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
  roles.projector = roles.alone() || roles.rank < roles.n;
  roles.compositor = roles.alone() || roles.rank >= roles.n;
  roles.projector_index = roles.projector ? (roles.alone() ? 0 : roles.rank) : -1;
  roles.compositor_index = roles.compositor ? (roles.alone() ? 0 : roles.rank - roles.n) : -1;
  return DistributedRun(scene, prefix, roles).run();
}

}  // namespace strata
