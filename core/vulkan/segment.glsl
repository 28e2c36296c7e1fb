// GLSL twin of core/segment.hpp, included by every shader that touches ray segments.
#ifndef STRATA_SEGMENT_GLSL
#define STRATA_SEGMENT_GLSL

struct Segment {
  float z_back;
  float len;
  float s_front;
  float s_back;
};

// Buffers hold segments as vec4 (z_back, len, s_front, s_back): copying a block member struct into a local
// one makes glslang emit stores that the SPIR-V validator rejects.
Segment unpack_segment(vec4 v) { return Segment(v.x, v.y, v.z, v.w); }
vec4 pack_segment(Segment s) { return vec4(s.z_back, s.len, s.s_front, s.s_back); }

// Padding for fixed-size sorting buffers: depth −∞ sorts after every real segment, length 0 adds nothing.
Segment null_segment() { return Segment(uintBitsToFloat(0xff800000u), 0.0, 0.0, 0.0); }

// A float's IEEE bits made monotonic (ascending key = ascending value), −0 as +0, as they compare equal.
// Integer keys because Vulkan lets a device flush subnormals to zero in float comparisons, where the host
// (and DESIGN.md's order) tells 1e-40 from 0; a bit cast is no float operation, so nothing flushes it.
uint order_key(float x) {
  uint f = floatBitsToUint(x);
  if (f == 0x80000000u) f = 0u;
  return ((f & 0x80000000u) != 0u) ? ~f : (f | 0x80000000u);
}

// DESIGN.md's visibility order, exactly as visibility_before() in segment.hpp (finite values; no NaN).
bool visibility_before(Segment a, Segment b) {
  const uint az = order_key(a.z_back), bz = order_key(b.z_back);
  if (az != bz) return az > bz;
  const uint al = order_key(a.len), bl = order_key(b.len);
  if (al != bl) return al > bl;
  const uint af = order_key(a.s_front), bf = order_key(b.s_front);
  if (af != bf) return af < bf;
  return order_key(a.s_back) < order_key(b.s_back);
}

// Every strata compute shader's local size (ComputeKernel::kLocalSize). A constant rather than
// gl_WorkGroupSize, which reads (1, 1, 1) in code included before the shader declares its size.
#define STRATA_LOCAL_SIZE 64

// Linear invocation index over the 2-D workgroup grid ComputeKernel::dispatch() uses.
uint invocation_index() {
  return (gl_WorkGroupID.y * gl_NumWorkGroups.x + gl_WorkGroupID.x) * STRATA_LOCAL_SIZE + gl_LocalInvocationID.x;
}

#endif
