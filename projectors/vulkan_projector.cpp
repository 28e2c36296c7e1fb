// The `vulkan` projector: the scalar reference's projection on the device. The mesh is uploaded once and
// kept there (vertices, scalars, cells); per frame every vertex is placed on screen and snapped
// (project_vertices.comp), each cell counts the pixels it covers into per-pixel counts, a large cell's box
// in blocks of its own (project_cells.comp), and then, batch by batch of tile rows (as the device's
// limits allow), fills its segments into its lists with a key of its visiting rank; the keys are sorted
// per list by the segmented sort (core/vulkan/segmented_sort.hpp) and the segments gathered in that order
// (project_gather.comp), so each list holds what `scalar` emits, in the order `scalar` emits it
// (DESIGN.md's coverage rule exactly, values in double precision as the CPU projectors compute them).
// A frame in several batches writes each cell's pixel box once, and each batch's fill runs only the
// cells whose box meets the batch's (project_bin.comp), not every cell of the mesh again.
// project() brings the lists back to the host; through DeviceProjection they stay on the device for a
// device sorter and compositor (the image stage's whole-device frame), and so do their sizes, unless a module
// reads them on the host: the counts are summed per tile row there (project_offsets.comp's rows mode), and
// only the rows' sums, the covered lists and the longest come back. There, a sorter whose result
// depends on segment values alone (every exact one) gets the lists as filled: the rank sort and gather,
// and the keys' 16 B a segment, are spared (list_order = as_needed).
#include <algorithm>
#include <array>
#include <bit>
#include <cstddef>
#include <cstring>

#include <glm/vec4.hpp>

#include "core/error.hpp"
#include "core/projector.hpp"
#include "core/vulkan/compute_kernel.hpp"
#include "core/vulkan/device_lists.hpp"
#include "core/vulkan/segmented_sort.hpp"
#include "core/vulkan/timestamp_queries.hpp"
#include "core/vulkan/transfers.hpp"
#include "core/vulkan/vulkan_buffer.hpp"
#include "core/vulkan/vulkan_context.hpp"
#include "projectors/cell_order.hpp"
#include "projectors/cell_projector.hpp"
#include "projectors/coverage.hpp"
#include "projectors/projection_driver.hpp"

#include "project_bin.spv.h"
#include "project_cells.spv.h"
#include "project_gather.spv.h"
#include "project_offsets.spv.h"
#include "project_vertices.spv.h"

namespace strata {
namespace {

struct VertexPush {
  uint32_t vertex_count;
};
struct CellPush {
  uint32_t count, mode, ordered, point_data;
  int32_t width, height, tiles_x;
  uint32_t list_begin, list_end, block_capacity;
  uint32_t keyed, cells_per_part, binned;
  alignas(16) glm::ivec4 batch_box;  // x0, x1, y0, y1 inclusive; at 64, where the shader's block puts an ivec4
};
static_assert(offsetof(CellPush, batch_box) == 64 && sizeof(CellPush) == 80, "project_cells.comp's push block");
// project_bin.comp: a batch's boxes, one a tile it holds rows of, the last spanning any past kBinBoxes.
constexpr std::size_t kBinBoxes = 6;
struct BinPush {
  uint32_t count, box_count;
  alignas(16) std::array<glm::ivec4, kBinBoxes> boxes;
};
static_assert(offsetof(BinPush, boxes) == 16 && sizeof(BinPush) == 112, "project_bin.comp's push block");
struct GatherPush {
  uint32_t segment_count, list_count;
};
struct OffsetsPush {
  uint32_t mode, first, count;
};
// project_offsets.comp: a chunk per invocation, and at most kSerialChunks chunk sums scanned by one.
constexpr uint32_t kOffsetChunk = 64, kSerialChunks = 4096;
enum Mode : uint32_t { kCount = 0, kFill = 1, kCountBlocks = 2, kFillBlocks = 3, kWriteBoxes = 4 };
// project_cells.comp's bindings of the cells (Tets0..Tets3).
constexpr std::size_t kCellParts = 4;
// A cell's pixel box (two 16-bit pairs) and its place in a batch's bin.
constexpr uint64_t kBoxBytes = 2 * sizeof(uint32_t), kBinBytes = sizeof(uint32_t);
// project_cells.comp's keys hold a segment's place in its list as a float.
constexpr std::size_t kMaxKeyedList = std::size_t{1} << 24;

// Every projector's parameters but the CPU's screen bins, which the device does not use (its order's
// sort of cells by depth runs on the host's `threads`), and what a whole-device frame spares.
std::vector<ParamSpec> vulkan_params() {
  std::vector<ParamSpec> p = projector_params();
  p.erase(std::remove_if(p.begin(), p.end(), [](const ParamSpec& s) { return s.name == "bin"; }), p.end());
  p.push_back({"list_order", std::string("as_needed"),
               "whole-device frames: as_needed leaves each list in the order the device wrote it when the sorter's "
               "result depends on segment values alone (every exact sorter), sparing the rank sort and gather; "
               "visiting always puts it in visiting order, as project() and scalar do",
               {"as_needed", "visiting"}});
  return p;
}

// Refused before any kernel is built: a driver may fail to build a shader that uses a feature it lacks
// before this error could name the feature.
VulkanContext& with_64_bit_shaders(VulkanContext& ctx) {
  if (!ctx.int64() || !ctx.float64())
    throw Error(std::string("render.projector (vulkan): the Vulkan device lacks ") +
                (!ctx.int64() && !ctx.float64() ? "shaderInt64 and shaderFloat64" : !ctx.int64() ? "shaderInt64" : "shaderFloat64") +
                ", which exact coverage (64-bit snapped vertices, double-precision values) needs; use a CPU projector");
  return ctx;
}

class VulkanProjector final : public Projector, public DeviceProjection {
 public:
  VulkanProjector(const ModuleParams& p, VulkanContext& ctx)
      : ctx_(with_64_bit_shaders(ctx)),
        order_(parse_cell_order(p.text("order"))),
        threads_(static_cast<int>(p.integer("threads"))),
        always_visiting_(p.text("list_order") == "visiting"),
        vertices_(ctx, project_vertices_spv, 4, sizeof(VertexPush), "project_vertices"),
        cells_(ctx, project_cells_spv, 12 + kCellParts - 1 + 2, sizeof(CellPush), "project_cells"),
        bin_(ctx, project_bin_spv, 2, sizeof(BinPush), "project_bin"),
        gather_(ctx, project_gather_spv, 4, sizeof(GatherPush), "project_gather"),
        offsets_(ctx, project_offsets_spv, 3, sizeof(OffsetsPush), "project_offsets"),
        timer_(ctx, 2),
        keys_(ctx),
        out_(ctx),
        sort_(ctx) {}

  SegmentLists project(const Mesh& mesh, const Camera& camera, const TileLayout& layout) override {
    count(mesh, camera, layout, true);
    const std::vector<uint32_t>& counts = list_sizes();
    SegmentLists lists;
    lists.allocate(layout, counts, std::move(spare_), threads_);
    // As the image stage does: the first frame of a size sets the batches, later ones reuse its buffers.
    if (host_capacity_.list_count != lists.list_count() || host_capacity_.segments == 0)
      host_capacity_ = {lists.list_count(), max_batch_segments()};
    for (Batch& b : plan_batches(lists, host_capacity_.segments)) {
      out_.reserve(b);
      fill_pass(b, out_);
      out_.download(b);
    }
    return lists;
  }

  DeviceProjection* on_device() override { return this; }

  const DeviceFrameShape& count(const Mesh& mesh, const Camera& camera, const TileLayout& layout, bool arrival_order_read) override {
    pass_seconds_ = {};
    sizes_read_ = false;
    visiting_batches_ = arrival_batches_ = binned_batches_ = cells_filled_ = 0;
    boxes_written_ = false;
    visiting_ = arrival_order_read || always_visiting_;
    upload_mesh(mesh);
    // Lists left as filled keep no visiting order, so the cells need no sort by depth for one.
    const std::vector<uint32_t> order = visiting_ ? cell_order(mesh, camera, order_, threads_) : std::vector<uint32_t>{};
    ordered_ = !order.empty();
    if (ordered_) upload_array<uint32_t>(ctx_, order_buffer_, order, "cell visiting order");
    else ensure_capacity(ctx_, order_buffer_, sizeof(uint32_t), "cell visiting order");
    frame_ = {&mesh, camera, layout};
    count_pass();
    shape_pass();
    // The fill keys each segment with its place in its list as a float, exact up to 2^24.
    if (visiting_ && shape_.stats.longest_list > kMaxKeyedList)
      throw Error("render.projector (vulkan): a pixel's list holds " + std::to_string(shape_.stats.longest_list) +
                  " segments, more than the " + std::to_string(kMaxKeyedList) +
                  " a list in visiting order may hold here; use a CPU projector" +
                  (arrival_order_read ? "" : ", or list_order = as_needed with an exact device sorter and compositor"));
    return shape_;
  }

  const std::vector<uint32_t>& list_sizes() override {
    if (!frame_.mesh) throw Error("internal: vulkan projector's list sizes read before it counted");
    if (!sizes_read_) {
      const std::size_t pixels = frame_.layout.pixel_count();
      size_buffer(host_counts_, pixels, "the per-pixel list counts of " + frame_name(frame_.camera.width, frame_.camera.height));
      download(ctx_, counts_, 0, host_counts_.data(), pixels * sizeof(uint32_t));
      sizes_read_ = true;
    }
    return host_counts_;
  }

  void fill(const Batch& b, DeviceLists& out) override {
    if (!frame_.mesh) throw Error("internal: vulkan projector filled before it counted");
    fill_pass(b, out);
  }

  // A batch's segments three times over on the device (filled, their keys, and in order), each with room
  // for a sorter's two copies: nine buffers of the batch within the heap, but each its own binding, so
  // a device whose binding range is the bound (a discrete GPU's 4 GiB) takes whole ranges.
  // Room is left for the cells' boxes and bin, which a frame in several batches allocates (12 B a cell;
  // a frame that would just fit the heap in one batch may so take two).
  uint64_t max_batch_segments() const override {
    const uint64_t held = boxes_.size() + bins_.size(), binning = can_bin() ? binning_bytes() : 0;
    return std::max<uint64_t>(1, DeviceLists::max_segments(ctx_, 9, binning > held ? binning - held : 0));
  }

  nlohmann::json report() const override {
    return {{"order", to_string(order_)}, {"cells_sorted_by_depth", ordered_}, {"segments", shape_.stats.segments},
            {"covered_pixels", shape_.stats.covered_pixels}, {"longest_list", shape_.stats.longest_list},
            {"list_sizes_downloaded", sizes_read_},
            {"device_seconds",
             pass_seconds_.count + pass_seconds_.offsets + pass_seconds_.bin + pass_seconds_.fill + pass_seconds_.rank_sort + pass_seconds_.gather},
            {"device_seconds_by_pass",
             {{"count", pass_seconds_.count}, {"offsets", pass_seconds_.offsets}, {"fill", pass_seconds_.fill},
              {"bin", pass_seconds_.bin}, {"rank_sort", pass_seconds_.rank_sort}, {"gather", pass_seconds_.gather}}},
            {"large_cell_blocks", blocks_listed_}, {"cell_bindings", cell_bindings()},
            {"batches_in_visiting_order", visiting_batches_}, {"batches_in_arrival_order", arrival_batches_},
            {"batches_binned", binned_batches_}, {"cells_filled", cells_filled_},
            {"mesh_uploads", mesh_uploads_}, {"rank_sort", sort_.report()}};
  }

 private:
  // The frame count() began, for the fills that follow.
  struct Frame {
    const Mesh* mesh = nullptr;
    Camera camera;
    TileLayout layout;
  };

  std::size_t cell_bindings() const {
    return static_cast<std::size_t>(std::count_if(cell_parts_.begin(), cell_parts_.end(), [](const Buffer& b) { return b.size() > 0; }));
  }

  // The mesh once, while the same mesh (same arrays) comes back frame after frame.
  void upload_mesh(const Mesh& mesh) {
    if (&mesh == mesh_ && mesh.tets.size() == mesh_cells_ && mesh.positions.size() == mesh_points_ &&
        mesh.scalars.data() == mesh_scalars_)
      return;
    // Each array in one binding but the cells, in up to kCellParts: a device whose storage-buffer range is
    // small (lavapipe's 128 MiB holds 8.4 M cells) still takes a mesh of four times that.
    const uint64_t range = ctx_.limits().maxStorageBufferRange, points = mesh.positions.size();
    const uint64_t per_part = range / sizeof(glm::uvec4);
    auto fits = [&](uint64_t bytes, const std::string& what) {
      if (bytes > range)
        throw Error("render.projector (vulkan): the mesh's " + what + " take " + std::to_string(bytes) +
                    " bytes on the device, more than a storage buffer can hold on this device (maxStorageBufferRange " +
                    std::to_string(range) + " bytes); use a CPU projector");
    };
    if (mesh.tets.size() > kCellParts * per_part)
      throw Error("render.projector (vulkan): the mesh's " + std::to_string(mesh.tets.size()) + " cells take " +
                  std::to_string(mesh.tets.size() * sizeof(glm::uvec4)) + " bytes on the device, more than the " +
                  std::to_string(kCellParts) + " storage buffers it may use for them can hold on this device (" +
                  std::to_string(kCellParts * per_part) + " cells at maxStorageBufferRange " + std::to_string(range) +
                  " bytes); use a CPU projector");
    fits(points * 4 * sizeof(double), std::to_string(points) + " vertices on screen (4 doubles each)");
    fits(mesh.scalars.size() * sizeof(float), std::to_string(mesh.scalars.size()) + " scalars");
    upload_array<float>(ctx_, positions_, std::span<const float>(&mesh.positions[0].x, mesh.positions.size() * 3), "mesh vertices");
    cells_per_part_ = static_cast<uint32_t>(std::min<uint64_t>(per_part, std::max<std::size_t>(mesh.tets.size(), 1)));
    for (std::size_t part = 0; part < kCellParts; ++part) {
      const std::size_t first = std::min(part * cells_per_part_, mesh.tets.size());
      const std::size_t n = std::min<std::size_t>(cells_per_part_, mesh.tets.size() - first);
      if (part == 0 || n > 0) upload_array<glm::uvec4>(ctx_, cell_parts_[part], std::span(mesh.tets).subspan(first, n), "mesh cells");
      else cell_parts_[part] = Buffer();
    }
    upload_array<float>(ctx_, scalars_, mesh.scalars, "mesh scalars");
    ensure_capacity(ctx_, screen_, mesh.positions.size() * 4 * sizeof(double), "vertices on screen");
    ensure_capacity(ctx_, snapped_, mesh.positions.size() * 2 * sizeof(int64_t), "snapped vertices");
    mesh_ = &mesh, mesh_cells_ = mesh.tets.size(), mesh_points_ = mesh.positions.size(), mesh_scalars_ = mesh.scalars.data();
    ++mesh_uploads_;
  }

  CellPush push(const Mesh& mesh, const Camera& camera, const TileLayout& layout, bool ordered, uint32_t mode, uint32_t count) const {
    return {count, mode, ordered ? 1u : 0u, mesh.scalar_location == ScalarLocation::point ? 1u : 0u, camera.width, camera.height,
            layout.tiles_x(), 0, 0, block_capacity_, 0, cells_per_part_, 0, {0, camera.width - 1, 0, camera.height - 1}};
  }

  // Binning packs box corners in 16 bits and binds a box and a rank per cell.
  bool can_bin() const {
    if (!frame_.mesh) return false;
    const uint64_t cells = frame_.mesh->tets.size(), range = ctx_.limits().maxStorageBufferRange;
    return frame_.camera.width < 65535 && frame_.camera.height < 65535 && cells > 0 && cells * kBoxBytes <= range &&
           (cells + 1) * kBinBytes <= range;
  }
  uint64_t binning_bytes() const { return frame_.mesh->tets.size() * kBoxBytes + (frame_.mesh->tets.size() + 1) * kBinBytes; }

  // The batch's cells (their ranks) into bins_, the frame's boxes first if this is its first such batch;
  // how many.
  uint32_t bin_pass(const Batch& b) {
    const Mesh& mesh = *frame_.mesh;
    const uint32_t cells = static_cast<uint32_t>(mesh.tets.size());
    ensure_capacity(ctx_, boxes_, uint64_t{cells} * kBoxBytes, "cell pixel boxes");
    ensure_capacity(ctx_, bins_, (uint64_t{cells} + 1) * kBinBytes, "batch cell bin");
    ctx_.run([&](VkCommandBuffer cmd) {
      timer_.reset(cmd);
      timer_.write(cmd, 0);
      copy_barrier(cmd);  // the batch before binned into and read this bin
      vkCmdFillBuffer(cmd, bins_.handle(), 0, kBinBytes, 0);
      compute_barrier(cmd);
      if (!boxes_written_) {
        bind_cells(cmd, push(mesh, frame_.camera, frame_.layout, ordered_, kWriteBoxes, cells), cells, dummy_, dummy_, dummy_, dummy_,
                   {uint64_t{cells} * 16 * 5, uint64_t{cells} * kBoxBytes});
        compute_barrier(cmd);
      }
      BinPush p{cells, 0, {}};
      int last_tile = -1;
      for (const TileRow& row : b.rows) {
        const TileRect t = frame_.layout.tile(row.tile);
        const glm::ivec4 r{t.x0, t.x0 + row.width - 1, row.y, row.y};
        if (row.tile != last_tile && p.box_count < kBinBoxes) p.boxes[p.box_count++] = r;
        glm::ivec4& q = p.boxes[p.box_count - 1];
        q = {std::min(q.x, r.x), std::max(q.y, r.y), std::min(q.z, r.z), std::max(q.w, r.w)};
        last_tile = row.tile;
      }
      bin_.dispatch(cmd, {&boxes_, &bins_}, &p, cells, {uint64_t{cells} * kBoxBytes, uint64_t{cells} * kBinBytes});
      compute_barrier(cmd);
      timer_.write(cmd, 1);
    });
    boxes_written_ = true;
    pass_seconds_.bin += timer_.seconds(0, 1);
    uint32_t binned = 0;
    download(ctx_, bins_, 0, &binned, sizeof binned);
    return binned;
  }

  void bind_cells(VkCommandBuffer cmd, const CellPush& p, uint64_t invocations, const Buffer& counts, const Buffer& out,
                  const Buffer& keys, const Buffer& offsets, Traffic traffic) {
    // A part the mesh does not reach binds the first in its place.
    auto part = [&](std::size_t k) { return cell_parts_[k].size() > 0 ? &cell_parts_[k] : &cell_parts_[0]; };
    cells_.dispatch(cmd,
                    {part(0), &scalars_, &screen_, &snapped_, &order_buffer_, &row_base_, &tile_col_, &counts, &out, &keys, &blocks_,
                     &offsets, part(1), part(2), part(3), &boxes_, &bins_},
                    &p, invocations, traffic);
  }

  // The vertices on screen and every list's count (in counts_, on the device); the large cells' blocks
  // listed for the fill.
  void count_pass() {
    const Mesh& mesh = *frame_.mesh;
    const Camera& camera = frame_.camera;
    const TileLayout& layout = frame_.layout;
    const bool ordered = ordered_;
    const std::vector<double> cam = {camera.target.x,    camera.target.y,    camera.target.z, camera.direction.x, camera.direction.y,
                                     camera.direction.z, camera.right.x,     camera.right.y,  camera.right.z,     camera.up.x,
                                     camera.up.y,        camera.up.z,        camera.world_width, camera.world_height,
                                     double(camera.width), double(camera.height)};
    upload_array<double>(ctx_, camera_, cam, "camera");
    const ListMap map(layout);
    std::vector<int32_t> row_base(map.row_base.size());
    for (std::size_t k = 0; k < row_base.size(); ++k) row_base[k] = static_cast<int32_t>(map.row_base[k]);
    upload_array<int32_t>(ctx_, row_base_, row_base, "list map rows");
    upload_array<int32_t>(ctx_, tile_col_, map.tile_col, "list map tile columns");
    const std::size_t pixels = layout.pixel_count();
    ensure_capacity(ctx_, counts_, pixels * sizeof(uint32_t), "per-pixel list counts");
    ensure_capacity(ctx_, dummy_, sizeof(Segment), "unused binding");
    // Bound by every cell pass, so they must exist before the first frame in several batches sizes them.
    ensure_capacity(ctx_, boxes_, kBoxBytes, "cell pixel boxes");
    ensure_capacity(ctx_, bins_, kBinBytes, "batch cell bin");
    const uint32_t cells = static_cast<uint32_t>(mesh.tets.size());
    for (;;) {
      ensure_capacity(ctx_, blocks_, (2 + 3 * std::size_t{block_capacity_}) * sizeof(uint32_t), "large-cell block list");
      const uint32_t header[2] = {0, UINT32_MAX};
      upload(ctx_, blocks_, 0, header, sizeof header);
      ctx_.run([&](VkCommandBuffer cmd) {
        timer_.reset(cmd);
        timer_.write(cmd, 0);
        vkCmdFillBuffer(cmd, counts_.handle(), 0, pixels * sizeof(uint32_t), 0);
        compute_barrier(cmd);
        const VertexPush vp{static_cast<uint32_t>(mesh.positions.size())};
        vertices_.dispatch(cmd, {&positions_, &camera_, &screen_, &snapped_}, &vp, vp.vertex_count,
                           {mesh.positions.size() * 12, mesh.positions.size() * (32 + 16)});
        compute_barrier(cmd);
        bind_cells(cmd, push(mesh, camera, layout, ordered, kCount, cells), cells, counts_, dummy_, dummy_, dummy_,
                   {uint64_t{cells} * 16 * 5, 0});
        compute_barrier(cmd);
        timer_.write(cmd, 1);
      });
      pass_seconds_.count += timer_.seconds(0, 1);
      uint32_t header_back[2];
      download(ctx_, blocks_, 0, header_back, sizeof header_back);
      if (header_back[1] != UINT32_MAX) throw_far_cell(header_back[1]);
      blocks_listed_ = header_back[0];
      if (header_back[0] <= block_capacity_) break;
      block_capacity_ = std::max(header_back[0], 2 * block_capacity_);  // room for every block, then again
    }
    if (blocks_listed_ > 0) {
      ctx_.run([&](VkCommandBuffer cmd) {
        timer_.reset(cmd);
        timer_.write(cmd, 0);
        bind_cells(cmd, push(mesh, camera, layout, ordered, kCountBlocks, blocks_listed_), blocks_listed_, counts_, dummy_, dummy_,
                   dummy_, {uint64_t{blocks_listed_} * 16 * 5, 0});
        compute_barrier(cmd);
        timer_.write(cmd, 1);
      });
      pass_seconds_.count += timer_.seconds(0, 1);
    }
  }

  // The frame's shape from its counts on the device (project_offsets.comp's rows mode): each row's
  // segments and longest list, the covered lists and the longest, 8 B a row back rather than 4 B a list.
  void shape_pass() {
    const TileLayout& layout = frame_.layout;
    const auto& rows = layout.rows();
    const uint32_t row_count = static_cast<uint32_t>(rows.size()), pixels = static_cast<uint32_t>(layout.pixel_count());
    row_firsts_.resize(rows.size());
    for (std::size_t r = 0; r < rows.size(); ++r) row_firsts_[r] = static_cast<uint32_t>(rows[r].list_begin);
    if (row_firsts_ != row_firsts_on_device_) {
      upload_array<uint32_t>(ctx_, row_table_, row_firsts_, "layout row table");
      row_firsts_on_device_ = row_firsts_;
    }
    const uint64_t out_bytes = (2 * uint64_t{row_count} + 3) * sizeof(uint32_t);
    ensure_capacity(ctx_, row_sums_, out_bytes, "per-row segment sums");
    ctx_.run([&](VkCommandBuffer cmd) {
      timer_.reset(cmd);
      timer_.write(cmd, 0);
      vkCmdFillBuffer(cmd, row_sums_.handle(), 0, out_bytes, 0);
      compute_barrier(cmd);
      const OffsetsPush p{3, row_count, pixels};
      const uint32_t chunks = (pixels + kOffsetChunk - 1) / kOffsetChunk;
      // Each chunk's counts, its binary search of the row table and the rows it crosses.
      const uint64_t table_reads = uint64_t{chunks} * (std::bit_width(row_count) + 1) + row_count;
      offsets_.dispatch(cmd, {&counts_, &row_table_, &row_sums_}, &p, chunks, {uint64_t{pixels} * 4 + table_reads * 4, out_bytes});
      compute_barrier(cmd);
      timer_.write(cmd, 1);
    });
    pass_seconds_.count += timer_.seconds(0, 1);
    row_sums_host_.resize(2 * std::size_t{row_count} + 3);
    download(ctx_, row_sums_, 0, row_sums_host_.data(), out_bytes);
    const uint32_t* totals = row_sums_host_.data() + 2 * std::size_t{row_count};
    if (totals[2] != 0)
      throw Error("render.projector (vulkan): a row of a tile of " + frame_name(frame_.camera.width, frame_.camera.height) +
                  " holds 2^32 segments or more, more than a batch can; use more tiles (render.tiles)");
    shape_.row_starts.resize(rows.size() + 1);
    uint64_t at = 0;
    for (std::size_t r = 0; r < rows.size(); ++r) shape_.row_starts[r] = at, at += row_sums_host_[r];
    shape_.row_starts[rows.size()] = at;
    shape_.row_longest.assign(row_sums_host_.begin() + row_count, row_sums_host_.begin() + 2 * std::size_t{row_count});
    shape_.stats = {at, totals[0], totals[1]};
  }

  // The batch's offsets into `out`: the exclusive scan of its lists' counts, level by level (a level's
  // chunk sums scanned by the level above, until one invocation can scan them).
  void offsets_pass(const Batch& b, DeviceLists& out) {
    std::vector<uint32_t> sizes;
    for (uint64_t n = b.list_count();;) {
      n = (n + kOffsetChunk - 1) / kOffsetChunk;
      sizes.push_back(static_cast<uint32_t>(n));
      if (n <= kSerialChunks) break;
    }
    if (scan_sums_.size() < sizes.size()) scan_sums_.resize(sizes.size()), scan_prefix_.resize(sizes.size());
    for (std::size_t l = 0; l < sizes.size(); ++l) {
      ensure_capacity(ctx_, scan_sums_[l], std::max<std::size_t>(sizes[l], 1) * sizeof(uint32_t), "offset scan sums");
      ensure_capacity(ctx_, scan_prefix_[l], (sizes[l] + 1) * sizeof(uint32_t), "offset scan prefixes");
    }
    const uint64_t lists = b.list_count();
    ctx_.run([&](VkCommandBuffer cmd) {
      timer_.reset(cmd);
      timer_.write(cmd, 0);
      scan_level(cmd, counts_, static_cast<uint32_t>(b.list_begin), static_cast<uint32_t>(lists), out.offsets(), sizes, 0);
      timer_.write(cmd, 1);
    });
    pass_seconds_.offsets += timer_.seconds(0, 1);
  }

  // in[first, first + n) to its exclusive prefix and total in out[0, n].
  void scan_level(VkCommandBuffer cmd, const Buffer& in, uint32_t first, uint32_t n, const Buffer& out, const std::vector<uint32_t>& sizes,
                  std::size_t level) {
    const uint32_t m = sizes[level];
    const Buffer& sums = scan_sums_[level];
    const OffsetsPush reduce{0, first, n};
    offsets_.dispatch(cmd, {&in, &sums, &dummy_}, &reduce, m, {uint64_t{n} * 4, uint64_t{m} * 4});
    compute_barrier(cmd);
    const Buffer* base = &sums;
    if (level + 1 == sizes.size()) {
      const OffsetsPush scan{1, 0, m};
      offsets_.dispatch(cmd, {&dummy_, &sums, &dummy_}, &scan, 1, {uint64_t{m} * 4, uint64_t{m} * 4});
    } else {
      scan_level(cmd, sums, 0, m, scan_prefix_[level], sizes, level + 1);
      base = &scan_prefix_[level];
    }
    compute_barrier(cmd);
    const OffsetsPush distribute{2, first, n};
    offsets_.dispatch(cmd, {&in, base, &out}, &distribute, m, {uint64_t{n} * 4 + uint64_t{m} * 4, (uint64_t{n} + 1) * 4});
    compute_barrier(cmd);
  }

  // The batch's segments into `out` (its offsets first, from the counts): in visiting order, or where
  // the frame needs none, straight into `out` in the order the atomic cursors hand out places.
  void fill_pass(const Batch& b, DeviceLists& out) {
    const bool visiting = visiting_;
    ++(visiting ? visiting_batches_ : arrival_batches_);
    offsets_pass(b, out);
    const Mesh& mesh = *frame_.mesh;
    const Camera& camera = frame_.camera;
    const TileLayout& layout = frame_.layout;
    const bool ordered = ordered_;
    if (visiting) keys_.reserve(b);
    const uint32_t cells = static_cast<uint32_t>(mesh.tets.size());
    const uint64_t bytes = b.segment_count() * sizeof(Segment);
    if (visiting) ensure_capacity(ctx_, filled_, std::max<uint64_t>(bytes, sizeof(Segment)), "filled segments");
    ensure_capacity(ctx_, cursor_, std::max<std::size_t>(b.list_count(), 1) * sizeof(uint32_t), "fill cursors");
    const Buffer& target = visiting ? filled_ : out.segments();
    const Buffer& keys = visiting ? keys_.segments() : dummy_;
    const Buffer& key_offsets = visiting ? keys_.offsets() : out.offsets();
    glm::ivec4 box{camera.width, -1, camera.height, -1};
    for (const TileRow& row : b.rows) {
      const TileRect t = layout.tile(row.tile);
      box = {std::min(box.x, t.x0), std::max(box.y, t.x0 + row.width - 1), std::min(box.z, row.y), std::max(box.w, row.y)};
    }
    // A batch of part of the frame runs only the cells whose box meets its own.
    const bool binned = b.list_count() < layout.pixel_count() && can_bin();
    const uint32_t items = binned ? bin_pass(b) : cells;
    binned_batches_ += binned;
    cells_filled_ += items;
    ctx_.run([&](VkCommandBuffer cmd) {
      timer_.reset(cmd);
      timer_.write(cmd, 0);
      // The keys' lists share the batch's offsets, and each list's fill cursor starts at its offset: both
      // copied on the device from `out`'s, which offsets_pass() has just written.
      copy_barrier(cmd);
      const VkBufferCopy offsets{0, 0, (b.list_count() + 1) * sizeof(uint32_t)}, cursors{0, 0, b.list_count() * sizeof(uint32_t)};
      if (visiting) vkCmdCopyBuffer(cmd, out.offsets().handle(), keys_.offsets().handle(), 1, &offsets);
      if (cursors.size) vkCmdCopyBuffer(cmd, out.offsets().handle(), cursor_.handle(), 1, &cursors);
      compute_barrier(cmd);
      CellPush p = push(mesh, camera, layout, ordered, kFill, items);
      p.list_begin = static_cast<uint32_t>(b.list_begin), p.list_end = static_cast<uint32_t>(b.list_end);
      p.keyed = visiting ? 1u : 0u;
      p.binned = binned ? 1u : 0u;
      p.batch_box = box;
      if (items > 0)
        bind_cells(cmd, p, items, cursor_, target, keys, key_offsets,
                   {uint64_t{items} * (16 * 5 + (binned ? kBinBytes : 0)), (visiting ? 2 : 1) * bytes});
      if (blocks_listed_ > 0) {
        CellPush pb = p;
        pb.mode = kFillBlocks, pb.count = blocks_listed_, pb.binned = 0;
        bind_cells(cmd, pb, blocks_listed_, cursor_, target, keys, key_offsets, {uint64_t{blocks_listed_} * 16 * 5, 0});
      }
      compute_barrier(cmd);
      timer_.write(cmd, 1);
    });
    pass_seconds_.fill += timer_.seconds(0, 1);
    if (!visiting) return;
    // The rank sort's classes, measured when it first runs: a whole-device frame for an exact sorter
    // never needs it.
    if (!rank_sort_measured_) sort_.measure(), rank_sort_measured_ = true;
    Batch keyed = b;
    keyed.device = &keys_;
    GpuSortStats stats;
    sort_.sort(keyed, stats);
    pass_seconds_.rank_sort += stats.device_seconds;
    ctx_.run([&](VkCommandBuffer cmd) {
      timer_.reset(cmd);
      timer_.write(cmd, 0);
      const GatherPush gp{static_cast<uint32_t>(b.segment_count()), static_cast<uint32_t>(b.list_count())};
      gather_.dispatch(cmd, {&filled_, &keys_.segments(), &keys_.offsets(), &out.segments()}, &gp, gp.segment_count,
                       {2 * bytes, bytes});
      compute_barrier(cmd);
      timer_.write(cmd, 1);
    });
    pass_seconds_.gather += timer_.seconds(0, 1);
  }

  VulkanContext& ctx_;
  CellOrder order_;
  int threads_;
  bool always_visiting_;
  ComputeKernel vertices_, cells_, bin_, gather_, offsets_;
  TimestampQueries timer_;
  DeviceLists keys_, out_;
  SegmentedSort sort_;
  std::vector<Buffer> scan_sums_, scan_prefix_;
  std::array<Buffer, kCellParts> cell_parts_;
  Buffer filled_, positions_, scalars_, order_buffer_, camera_, screen_, snapped_, row_base_, tile_col_, counts_, blocks_, cursor_, dummy_;
  // A frame in several batches: each cell's pixel box (written at its first such batch) and a batch's bin.
  Buffer boxes_, bins_;
  bool boxes_written_ = false;
  Frame frame_;
  // The frame's counts on the host where a module reads them (list_sizes()), their memory kept from frame
  // to frame: a fresh 4 MB a frame at 1024² costs as much in page faults as a GPU's whole count pass.
  std::vector<uint32_t> host_counts_;
  bool sizes_read_ = false;
  // The frame's shape, and what makes it: the layout's rows' first lists (the device's copy kept while the
  // layout stays), each row's sum.
  DeviceFrameShape shape_;
  std::vector<uint32_t> row_firsts_, row_firsts_on_device_, row_sums_host_;
  Buffer row_table_, row_sums_;
  bool ordered_ = false, visiting_ = true, rank_sort_measured_ = false;
  const Mesh* mesh_ = nullptr;
  std::size_t mesh_cells_ = 0, mesh_points_ = 0;
  const float* mesh_scalars_ = nullptr;
  uint32_t block_capacity_ = 4096, blocks_listed_ = 0, cells_per_part_ = 1;
  uint64_t mesh_uploads_ = 0, visiting_batches_ = 0, arrival_batches_ = 0, binned_batches_ = 0;
  // The cells the frame's fills ran, a cell once a batch (large cells' blocks apart).
  uint64_t cells_filled_ = 0;
  struct {
    std::size_t list_count = 0;
    uint64_t segments = 0;
  } host_capacity_;
  // The frame's GPU-timestamp seconds in each pass.
  struct PassSeconds {
    double count = 0.0, offsets = 0.0, bin = 0.0, fill = 0.0, rank_sort = 0.0, gather = 0.0;
  } pass_seconds_;
};

[[maybe_unused]] const bool registered = ProjectorRegistry::instance().add(
    {"vulkan",
     "the scalar reference's projection on the Vulkan device: mesh kept there, vertices snapped in double "
     "precision, exact 64/128-bit edge functions (top-left rule), lists in visiting order; the same segments as "
     "scalar (needs shaderInt64 and shaderFloat64)",
     vulkan_params(), [](const ModuleEnv& env) { return std::make_unique<VulkanProjector>(env.params, *env.vulkan); }, true});

}  // namespace
}  // namespace strata
