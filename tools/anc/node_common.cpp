// SPDX-License-Identifier: Apache-2.0
#include "node_common.hpp"

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

namespace anc::cli {

std::string read_config_text(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw std::runtime_error(path + ": cannot read the configuration file");
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

void check_networked(const io::RunConfig& rc, const std::string& path) {
  if (rc.transport.kind != "zeromq")
    throw std::runtime_error(path + ": transport.kind must be \"zeromq\" for networked nodes (anc node, anc cluster)");
  if (rc.engine.strategy != Strategy::diffusion)
    throw std::runtime_error(path + ": networked nodes run diffusion only");
  if (!rc.engine.drop_links.empty())
    throw std::runtime_error(path + ": network.drop_link is for the single-process engine (anc process) only");
  if (rc.coupled())
    throw std::runtime_error(path +
                             ": the coupled plant (paths.secondary_matrix, [room]) runs in one process only "
                             "(anc process) for now");
}

std::string weights_header(std::size_t m1, std::size_t m2) {
  std::string h = "node,step,frame";
  for (std::size_t i = 0; i < m1; ++i) h += ",w" + std::to_string(i);
  for (std::size_t i = 0; i < m2; ++i) h += ",h" + std::to_string(i);
  return h;
}

void write_weights(const std::string& path, std::size_t node, const WeightLog& log) {
  if (path.empty()) return;
  const std::string tmp = path + ".tmp";
  {
    std::ofstream f(tmp);
    f << weights_header(log.m1, log.m2) << "\n";
    char buf[32];
    for (const WeightLog::Row& r : log.rows) {
      f << node << "," << r.step << "," << r.frame;
      for (const double v : r.values) {
        std::snprintf(buf, sizeof buf, ",%.17g", v);
        f << buf;
      }
      f << "\n";
    }
    if (!f) throw std::runtime_error(path + ": cannot write");
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) throw std::runtime_error(path + ": cannot rename into place");
}

namespace {

nlohmann::json histogram(std::vector<std::uint32_t> v) {
  std::sort(v.begin(), v.end());
  nlohmann::json h = nlohmann::json::array();
  for (std::size_t i = 0; i < v.size();) {
    std::size_t j = i;
    while (j < v.size() && v[j] == v[i]) ++j;
    h.push_back({v[i], j - i});
    i = j;
  }
  return h;
}

}  // namespace

void write_node_stats(const std::string& path, std::size_t node, std::uint64_t frames, const NodePowers& p,
                      const net::TransportStats& t, const NodeStats& s, std::int64_t died_at,
                      const RoundTimes* rounds) {
  if (path.empty()) return;
  nlohmann::json j;
  if (rounds) j["rounds"] = {{"wait_us", histogram(rounds->wait_us)}, {"period_us", histogram(rounds->period_us)}};
  j["node"] = node;
  j["frames"] = frames;
  j["sum_d2"] = p.d;
  j["sum_e2"] = p.e;
  j["sum_d2_tail"] = p.tail_d;
  j["sum_e2_tail"] = p.tail_e;
  j["tail_frames"] = p.at > p.tail_from ? p.at - p.tail_from : 0;
  j["died_at_step"] = died_at;
  j["combines"] = s.combines;
  j["estimates_used"] = s.used;
  j["estimates_missing"] = s.missing;
  j["late"] = s.stale;
  j["inbox_full"] = t.inbox_full;
  j["outbox_full"] = t.outbox_full;
  j["auth_denied"] = t.auth_denied;
  std::uint64_t sent = 0, received = 0, send_full = 0, dropped = 0;
  nlohmann::json lost = nlohmann::json::array(), links = nlohmann::json::array();
  for (const net::LinkStats& l : t.links) {
    sent += l.sent;
    received += l.received;
    send_full += l.send_full;
    dropped += l.dropped;
    links.push_back({{"neighbour", l.node},
                     {"sent", l.sent},
                     {"received", l.received},
                     {"send_full", l.send_full},
                     {"dropped", l.dropped},
                     {"lost", l.lost}});
    if (l.lost) lost.push_back({{"neighbour", l.node}, {"step", l.lost_at_step}});
  }
  j["sent"] = sent;
  j["received"] = received;
  j["send_full"] = send_full;
  j["fault_dropped"] = dropped;
  j["lost_neighbours"] = lost;
  j["links"] = links;
  nlohmann::json rej;
  for (std::size_t i = 1; i < net::kRejectClasses; ++i)
    rej[net::to_string(static_cast<net::Reject>(i))] = t.rejected.n[i];
  j["rejected"] = rej;
  const std::string tmp = path + ".tmp";
  {
    std::ofstream f(tmp);
    f << j.dump(2) << "\n";
    if (!f) throw std::runtime_error(path + ": cannot write");
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) throw std::runtime_error(path + ": cannot rename into place");
}

}  // namespace anc::cli
