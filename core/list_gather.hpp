#pragma once
#include <cstdint>

#include "core/segment.hpp"

namespace strata {

// Where a frame's segments come from when its lists' own array does not hold them yet: an MPI compositor
// keeps the N projection ranks' shares as they arrived, and a list is its N sub-lists in rank order. The
// lists' offsets are final; their segments are copied batch by batch where the batch is first read: by
// the device path as the upload's own copy (into mapped memory or the staging buffer), by a compositor
// that gathers (Compositor::gathers_lists: the fused CPU one) list by list as it loads each, and
// otherwise by the host path in a pass over the batch before it is sorted (on the host a batch is the
// whole frame unless render.batch_segments cuts it: smaller batches cost the modules more per call than
// their cache saves).
class ListGather {
 public:
  virtual ~ListGather() = default;
  // Segments [first, first + count) of the frame, in list order, to `out`.
  virtual void gather(uint64_t first, uint64_t count, Segment* out) const = 0;
  // The whole of list `list` (its index in the frame's lists) to `out`: what a module that gathers list by
  // list calls, with no search for the list a segment range starts in.
  virtual void gather_list(std::size_t list, Segment* out) const = 0;
};

}  // namespace strata
