// SPDX-License-Identifier: Apache-2.0
#include "anc/net/wire.hpp"

#include <cmath>
#include <cstring>
#include <type_traits>

namespace anc::net {
namespace {

template <class V>
void put(unsigned char* p, V v) noexcept {
  std::memcpy(p, &v, sizeof v);  // little-endian hosts (x86-64, aarch64)
}
template <class V>
V get(const unsigned char* p) noexcept {
  V v;
  std::memcpy(&v, p, sizeof v);
  return v;
}

std::size_t value_size(SampleType t) noexcept {
  switch (t) {
    case SampleType::q15:
      return 2;
    case SampleType::f32:
      return 4;
    case SampleType::f64:
      return 8;
    default:
      return 0;
  }
}

}  // namespace

std::uint32_t fnv1a(const unsigned char* p, std::size_t n) noexcept {
  std::uint32_t h = 2166136261u;
  for (std::size_t i = 0; i < n; ++i) h = (h ^ p[i]) * 16777619u;
  return h;
}

std::uint64_t config_hash(const std::string& text) noexcept {
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char c : text) h = (h ^ c) * 1099511628211ull;
  return h;
}

template <class T>
void encode(const WireHeader& h, const T* values, std::vector<unsigned char>& out) {
  const std::size_t count = h.kind == MsgKind::estimate ? std::size_t{h.m1} + h.m2 : 0;
  const std::size_t vs = h.kind == MsgKind::estimate ? sizeof(T) : 0;
  out.resize(kWireHeader + count * vs + kWireTrailer);
  unsigned char* p = out.data();
  put(p + 0, kWireMagic);
  put(p + 4, kWireVersion);
  put(p + 6, static_cast<std::uint8_t>(h.kind));
  put(p + 7, static_cast<std::uint8_t>(h.kind == MsgKind::estimate ? sample_type_of<T>() : SampleType::none));
  put(p + 8, h.sender);
  put(p + 12, h.target);
  put(p + 16, h.step);
  put(p + 24, h.phase);
  put(p + 26, std::uint16_t{0});
  put(p + 28, h.kind == MsgKind::estimate ? h.m1 : 0u);
  put(p + 32, h.kind == MsgKind::estimate ? h.m2 : 0u);
  put(p + 36, h.config_hash);
  if (count) std::memcpy(p + kWireHeader, values, count * vs);
  put(p + out.size() - kWireTrailer, fnv1a(p, out.size() - kWireTrailer));
}

template <class T>
Reject decode(std::span<const unsigned char> b, const WireExpect& x, WireHeader& h, T* values) noexcept {
  // No valid message of this network, of any sample type (f64 the widest), is longer.
  const std::size_t largest = kWireHeader + (std::size_t{x.m1} + x.m2) * sizeof(double) + kWireTrailer;
  if (b.size() < kWireHeader + kWireTrailer) return Reject::truncated;
  if (b.size() > largest) return Reject::oversized;
  const unsigned char* p = b.data();
  if (get<std::uint32_t>(p) != kWireMagic) return Reject::bad_magic;
  if (get<std::uint16_t>(p + 4) != kWireVersion) return Reject::wrong_version;
  const auto kind = get<std::uint8_t>(p + 6);
  if (kind < 1 || kind > 3) return Reject::bad_kind;
  h.kind = static_cast<MsgKind>(kind);
  h.type = static_cast<SampleType>(get<std::uint8_t>(p + 7));
  // An estimate is read only as T: its type, and the expected one, are T's.
  const bool estimate = h.kind == MsgKind::estimate;
  if (estimate && (h.type != sample_type_of<T>() || x.type != sample_type_of<T>())) return Reject::wrong_type;
  h.sender = get<std::uint32_t>(p + 8);
  h.target = get<std::uint32_t>(p + 12);
  h.step = get<std::uint64_t>(p + 16);
  h.phase = get<std::uint16_t>(p + 24);
  h.m1 = get<std::uint32_t>(p + 28);
  h.m2 = get<std::uint32_t>(p + 32);
  h.config_hash = get<std::uint64_t>(p + 36);
  // The sizes the header claims, checked without overflow before the
  // checksum is read at the end they imply.
  if (estimate && (h.m1 != x.m1 || h.m2 != x.m2 || h.type != x.type)) {
    if (std::uint64_t{h.m1} + h.m2 > std::uint64_t{x.m1} + x.m2) return Reject::oversized;
    return Reject::wrong_size;
  }
  if (!estimate && (h.m1 != 0 || h.m2 != 0 || h.type != SampleType::none)) return Reject::wrong_size;
  const std::size_t want =
      kWireHeader + (estimate ? (std::size_t{h.m1} + h.m2) * value_size(h.type) : 0) + kWireTrailer;
  if (b.size() < want) return Reject::truncated;
  if (b.size() > want) return Reject::oversized;
  if (get<std::uint32_t>(p + want - kWireTrailer) != fnv1a(p, want - kWireTrailer)) return Reject::bad_checksum;
  if (h.sender >= x.sender_ok.size() || !x.sender_ok[h.sender] || h.sender == x.self) return Reject::unknown_sender;
  if (h.target != kAllTargets && h.target != x.self) return Reject::wrong_target;
  if (estimate) {
    const std::size_t n = std::size_t{h.m1} + h.m2;
    std::memcpy(values, p + kWireHeader, n * sizeof(T));
    if constexpr (std::is_floating_point_v<T>) {
      for (std::size_t i = 0; i < n; ++i)
        if (!std::isfinite(values[i])) return Reject::non_finite;
    }
  }
  return Reject::ok;
}

const char* to_string(Reject r) noexcept {
  switch (r) {
    case Reject::ok:
      return "ok";
    case Reject::truncated:
      return "truncated";
    case Reject::oversized:
      return "oversized";
    case Reject::bad_magic:
      return "bad_magic";
    case Reject::wrong_version:
      return "wrong_version";
    case Reject::bad_kind:
      return "bad_kind";
    case Reject::bad_checksum:
      return "bad_checksum";
    case Reject::wrong_size:
      return "wrong_size";
    case Reject::wrong_type:
      return "wrong_type";
    case Reject::non_finite:
      return "non_finite";
    case Reject::unknown_sender:
      return "unknown_sender";
    case Reject::wrong_target:
      return "wrong_target";
    case Reject::count_:
      break;
  }
  return "?";
}

template void encode<float>(const WireHeader&, const float*, std::vector<unsigned char>&);
template void encode<double>(const WireHeader&, const double*, std::vector<unsigned char>&);
template Reject decode<float>(std::span<const unsigned char>, const WireExpect&, WireHeader&, float*) noexcept;
template Reject decode<double>(std::span<const unsigned char>, const WireExpect&, WireHeader&, double*) noexcept;
template void encode<std::int16_t>(const WireHeader&, const std::int16_t*, std::vector<unsigned char>&);
template Reject decode<std::int16_t>(std::span<const unsigned char>, const WireExpect&, WireHeader&,
                                     std::int16_t*) noexcept;

}  // namespace anc::net
