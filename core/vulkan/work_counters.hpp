#pragma once
#include <cstdint>

#include <nlohmann/json.hpp>

namespace strata {

// What the device did (DESIGN.md "Run record", `work`): dispatches and invocations; the bytes the kernels
// read and wrote, as each dispatch's caller counts them from the lists that kernel processed; the bytes
// copied between host and device each way (a memcpy into mapped memory counts as a copy to the device);
// and GPU-timestamp seconds. The pipeline takes a snapshot before and after each phase.
struct WorkCounters {
  uint64_t dispatches = 0, invocations = 0, bytes_read = 0, bytes_written = 0, host_to_device = 0, device_to_host = 0;
  double gpu_seconds = 0.0;

  WorkCounters& operator+=(const WorkCounters& o) {
    dispatches += o.dispatches, invocations += o.invocations, bytes_read += o.bytes_read, bytes_written += o.bytes_written;
    host_to_device += o.host_to_device, device_to_host += o.device_to_host, gpu_seconds += o.gpu_seconds;
    return *this;
  }
  WorkCounters operator-(const WorkCounters& o) const {
    WorkCounters d = *this;
    d.dispatches -= o.dispatches, d.invocations -= o.invocations, d.bytes_read -= o.bytes_read, d.bytes_written -= o.bytes_written;
    d.host_to_device -= o.host_to_device, d.device_to_host -= o.device_to_host, d.gpu_seconds -= o.gpu_seconds;
    return d;
  }
  nlohmann::json to_json() const {
    return {{"dispatches", dispatches},   {"invocations", invocations},       {"bytes_read", bytes_read},
            {"bytes_written", bytes_written}, {"host_to_device_bytes", host_to_device}, {"device_to_host_bytes", device_to_host},
            {"gpu_seconds", gpu_seconds}};
  }
};

// The bytes one dispatch's kernel reads and writes, as its caller counts them.
struct Traffic {
  uint64_t read = 0, written = 0;
};

}  // namespace strata
