// SPDX-License-Identifier: Apache-2.0
// The wire format of the node exchange (SPEC §13): one binary message per
// estimate, hello/heartbeat or goodbye, little-endian, fixed header:
//
//   offset size field
//        0    4 magic "ANCN"
//        4    2 version (kWireVersion)
//        6    1 kind (hello, estimate, bye)
//        7    1 sample type (none, f32, f64, q15)
//        8    4 sender (node index)
//       12    4 target (node index, or kAllTargets)
//       16    8 step (combine step from the start of the run)
//       24    2 phase (exchange phase within a step: 0; room for the
//               two-message controllers of §12)
//       26    2 reserved (0)
//       28    4 m1 (fast values in the payload)
//       32    4 m2 (slow values)
//       36    8 config hash (hello; 0 otherwise)
//       44    … payload: m1 + m2 values of the sample type
//      end    4 checksum: FNV-1a (32 bit) of every byte before it
//
// decode() accepts a message only when every field is what this node
// expects; anything else is counted by class and dropped, so a malformed
// message never reaches the combine.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace anc::net {

inline constexpr std::uint32_t kWireMagic = 0x4E434E41;  // "ANCN" little-endian
inline constexpr std::uint16_t kWireVersion = 1;
inline constexpr std::size_t kWireHeader = 44;
inline constexpr std::size_t kWireTrailer = 4;
inline constexpr std::uint32_t kAllTargets = 0xFFFFFFFFu;

enum class MsgKind : std::uint8_t { hello = 1, estimate = 2, bye = 3 };
enum class SampleType : std::uint8_t { none = 0, f32 = 1, f64 = 2, q15 = 3 };

/// float: f32, double: f64, int16_t: q15 (Q15 weights in the node's
/// weight_lsb() units).
template <class T>
constexpr SampleType sample_type_of() noexcept {
  return sizeof(T) == 2 ? SampleType::q15 : sizeof(T) == 4 ? SampleType::f32 : SampleType::f64;
}

struct WireHeader {
  MsgKind kind = MsgKind::estimate;
  SampleType type = SampleType::none;
  std::uint32_t sender = 0;
  std::uint32_t target = kAllTargets;
  std::uint64_t step = 0;
  std::uint16_t phase = 0;
  std::uint32_t m1 = 0, m2 = 0;
  std::uint64_t config_hash = 0;
};

std::uint32_t fnv1a(const unsigned char* p, std::size_t n) noexcept;

/// Encodes a message into `out` (resized once to the message's size; reuse
/// the buffer to avoid allocating). `values` has m1 + m2 entries (estimate).
template <class T>
void encode(const WireHeader& h, const T* values, std::vector<unsigned char>& out);

/// Why a message was dropped.
enum class Reject : std::uint8_t {
  ok = 0,
  truncated,  // shorter than header + trailer, or than its sizes say
  oversized,  // longer than its sizes say, or than any valid message
  bad_magic,
  wrong_version,
  bad_kind,
  bad_checksum,
  wrong_size,      // m1, m2 or sample type not this network's
  wrong_type,      // an estimate whose sample type (or the expected one) is not T's
  non_finite,      // NaN or Inf in the payload (f32, f64)
  unknown_sender,  // not a neighbour of this node (or the node itself)
  wrong_target,    // addressed to another node
  count_
};
inline constexpr std::size_t kRejectClasses = static_cast<std::size_t>(Reject::count_);
const char* to_string(Reject r) noexcept;

/// What a node expects: its index, the sizes and sample type, and which
/// senders are its neighbours (sender_ok[l]).
struct WireExpect {
  std::uint32_t self = 0;
  std::uint32_t m1 = 0, m2 = 0;
  SampleType type = SampleType::f64;
  std::vector<char> sender_ok;  // one per node of the network
};

/// Checks `bytes` against `expect`; on ok fills `h` and, for an estimate,
/// copies the payload into `values` (m1 + m2 entries of T). An estimate is
/// read only as the type it carries: its sample type, and expect.type, must
/// be sample_type_of<T>() (else Reject::wrong_type, nothing copied).
template <class T>
Reject decode(std::span<const unsigned char> bytes, const WireExpect& expect, WireHeader& h, T* values) noexcept;

/// Counts of dropped messages, by class.
struct RejectCounts {
  std::array<std::uint64_t, kRejectClasses> n{};
  void add(Reject r) noexcept { ++n[static_cast<std::size_t>(r)]; }
  std::uint64_t total() const noexcept {
    std::uint64_t t = 0;
    for (std::size_t i = 1; i < kRejectClasses; ++i) t += n[i];
    return t;
  }
};

/// A 64-bit hash (FNV-1a) of the configuration text every node must share.
std::uint64_t config_hash(const std::string& text) noexcept;

}  // namespace anc::net
