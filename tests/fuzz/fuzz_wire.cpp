// SPDX-License-Identifier: Apache-2.0
// libFuzzer target: the node exchange's wire decoder (anc::net::decode).
// Input: 6 bytes choose what the receiving node expects, the rest is the
// message.
//   byte 0  bit 0: sample type f64 (else f32); bit 1: the message's last 4
//           bytes are replaced by its FNV-1a checksum, so the fuzzer gets
//           past the checksum to the field checks
//   byte 1  nodes (1 + b % 8); byte 2: this node (b % nodes); byte 3: which
//           nodes are neighbours (bit l)
//   byte 4  m1 (b % 33); byte 5: m2 (b % 33)
// Properties: no crash or sanitizer report; a message decode() accepts is
// exactly what this node expects (sizes, type, a neighbour other than
// itself, addressed to it or to all, finite values), has the length its
// sizes give, and encodes back to the same bytes (apart from the reserved
// field, which decode() does not read) and decodes again to the same
// header and values.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <span>
#include <vector>

#include "anc/net/wire.hpp"

namespace {

using anc::net::MsgKind;
using anc::net::Reject;
using anc::net::SampleType;

void check(bool ok) {
  if (!ok) std::abort();
}

template <class T>
void run(std::vector<unsigned char>& msg, const anc::net::WireExpect& x) {
  const std::size_t n = std::size_t{x.m1} + x.m2;
  std::vector<T> values(n + 1);
  anc::net::WireHeader h;
  const Reject r = anc::net::decode<T>(std::span<const unsigned char>(msg), x, h, values.data());
  if (r != Reject::ok) {
    check(static_cast<std::size_t>(r) < anc::net::kRejectClasses);
    return;
  }
  const bool estimate = h.kind == MsgKind::estimate;
  check(h.kind == MsgKind::hello || estimate || h.kind == MsgKind::bye);
  check(h.sender < x.sender_ok.size() && x.sender_ok[h.sender] && h.sender != x.self);
  check(h.target == x.self || h.target == anc::net::kAllTargets);
  if (estimate) {
    check(h.m1 == x.m1 && h.m2 == x.m2 && h.type == x.type);
    for (std::size_t i = 0; i < n; ++i) check(std::isfinite(values[i]));
  } else {
    check(h.m1 == 0 && h.m2 == 0 && h.type == SampleType::none);
  }
  const std::size_t count = estimate ? n : 0;
  check(msg.size() == anc::net::kWireHeader + count * sizeof(T) + anc::net::kWireTrailer);

  std::vector<unsigned char> again;
  anc::net::encode<T>(h, values.data(), again);
  check(again.size() == msg.size());
  for (std::size_t i = 0; i + anc::net::kWireTrailer < msg.size(); ++i)
    if (i != 26 && i != 27) check(again[i] == msg[i]);
  anc::net::WireHeader h2;
  std::vector<T> values2(n + 1);
  check(anc::net::decode<T>(std::span<const unsigned char>(again), x, h2, values2.data()) == Reject::ok);
  check(h2.kind == h.kind && h2.type == h.type && h2.sender == h.sender && h2.target == h.target && h2.step == h.step &&
        h2.phase == h.phase && h2.m1 == h.m1 && h2.m2 == h.m2 && h2.config_hash == h.config_hash);
  check(std::memcmp(values.data(), values2.data(), count * sizeof(T)) == 0);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 6) return 0;
  const bool f64 = (data[0] & 1) != 0, fix_checksum = (data[0] & 2) != 0;
  anc::net::WireExpect x;
  const std::uint32_t nodes = 1 + data[1] % 8;
  x.self = data[2] % nodes;
  x.sender_ok.resize(nodes);
  for (std::uint32_t l = 0; l < nodes; ++l) x.sender_ok[l] = static_cast<char>((data[3] >> l) & 1);
  x.m1 = data[4] % 33;
  x.m2 = data[5] % 33;
  x.type = f64 ? SampleType::f64 : SampleType::f32;
  // An exact-size copy, so that ASan sees any read past the message's end.
  std::vector<unsigned char> msg(data + 6, data + size);
  if (fix_checksum && msg.size() >= anc::net::kWireTrailer) {
    const std::uint32_t c = anc::net::fnv1a(msg.data(), msg.size() - anc::net::kWireTrailer);
    std::memcpy(msg.data() + msg.size() - anc::net::kWireTrailer, &c, sizeof c);
  }
  if (f64)
    run<double>(msg, x);
  else
    run<float>(msg, x);
  return 0;
}
