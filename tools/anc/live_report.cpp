// SPDX-License-Identifier: Apache-2.0
#include "live_report.hpp"

#include <algorithm>
#include <cstdio>

#include "json_report.hpp"
#include "live_common.hpp"

namespace anc::cli {
namespace {

/// The figures both outputs show.
struct LiveTotals {
  double tail_from = 0.0, period_us = 0.0;
  LiveTail all, clean;
  std::size_t void_rows = 0;  // rows of the last third left out: silent or non-finite inputs
  double p50 = 0.0, p99 = 0.0, max_us = 0.0;
};

LiveTotals totals(const LiveResult& r) {
  LiveTotals tl;
  tl.tail_from = r.on_at + (r.t_end - r.on_at) * 2.0 / 3.0;
  tl.all = summarize_tail(r.history, r.history_t, r.history_xruns, r.xruns, r.reference, tl.tail_from, false,
                          r.history_void);
  tl.clean =
      summarize_tail(r.history, r.history_t, r.history_xruns, r.xruns, r.reference, tl.tail_from, true, r.history_void);
  for (std::size_t i = 0; i < r.history_t.size(); ++i)
    if (r.history_t[i] >= tl.tail_from && i < r.history_void.size() && r.history_void[i]) ++tl.void_rows;
  tl.period_us = r.rate > 0 && r.period ? 1e6 * static_cast<double>(r.period) / r.rate : 0.0;
  tl.p50 = percentile(r.callback_us, 0.5);
  tl.p99 = percentile(r.callback_us, 0.99);
  for (float v : r.callback_us) tl.max_us = std::max(tl.max_us, static_cast<double>(v));
  return tl;
}

/// A node's last third this far above its ANC-off level is louder than ANC
/// off (an ANC with no effect reads 0 dB give or take the measurement's
/// noise).
constexpr double kLouderDb = 1.0;

/// " -12.3" or " n/a" (no figure).
std::string db_text(double v) {
  if (!std::isfinite(v)) return " n/a";
  char buf[32];
  std::snprintf(buf, sizeof buf, " %.1f", v);
  return buf;
}

}  // namespace

void judge_live_result(LiveResult& r) {
  if (r.exit_code) return;
  const LiveTotals tl = totals(r);
  for (std::size_t k = 0; k < r.nodes; ++k) {
    if (!(tl.all.att[k] > kLouderDb)) continue;
    char buf[160];
    std::snprintf(buf, sizeof buf, "node %zu ended louder than with ANC off (%+.1f dB over the last third)", k + 1,
                  tl.all.att[k]);
    r.stop_reason = buf;
    r.exit_code = 1;
    return;
  }
  std::uint64_t before_tail = 0;
  for (std::size_t i = 0; i < r.history_t.size() && i < r.history_resets.size(); ++i)
    if (r.history_t[i] < tl.tail_from) before_tail = r.history_resets[i];
  if (r.watchdog_resets > before_tail) {
    r.stop_reason = "the engine's watchdog still reset nodes at the end (" +
                    std::to_string(r.watchdog_resets - before_tail) +
                    " resets in the last third): the loop diverges, or the model or the inputs are unusable";
    r.exit_code = 1;
    return;
  }
}

void print_live_summary(const LiveResult& r) {
  const LiveTotals tl = totals(r);
  const double pus = tl.period_us;
  std::printf("anc live: %s after %.2f s (%s), %zu nodes at %.0f Hz, period %llu frames (%.0f us)\n",
              r.exit_code ? "FAILED" : "done", r.t_end, r.stop_reason.c_str(), r.nodes, r.rate,
              static_cast<unsigned long long>(r.period), pus);
  const auto print_tail = [&](const LiveTail& tail) {
    for (std::size_t k = 0; k < r.nodes; ++k) std::printf(" node %zu%s dB", k + 1, db_text(tail.att[k]).c_str());
    std::printf(" | total%s dB\n", db_text(tail.total).c_str());
  };
  std::printf("  attenuation vs ANC off (last third, from %.1f s):", tl.tail_from);
  print_tail(tl.all);
  std::string missing;
  for (std::size_t k = 0; k < r.nodes; ++k)
    if (!(k < r.reference.size() && r.reference[k] > 0.0)) missing.append(1, ' ').append(std::to_string(k + 1));
  if (!missing.empty())
    std::printf("  warning: no ANC-off reference for node(s)%s (silent warm-up): no attenuation figure\n",
                missing.c_str());
  if (tl.void_rows)
    std::printf("  %.1f s of the last third left out: silent or non-finite inputs\n",
                static_cast<double>(tl.void_rows) * r.row_s);
  if (tl.clean.rows != tl.all.rows) {
    std::printf(
        "  without the %.1f s near xruns (%.1f s left):", static_cast<double>(tl.all.rows - tl.clean.rows) * r.row_s,
        static_cast<double>(tl.clean.rows) * r.row_s);
    if (tl.clean.rows)
      print_tail(tl.clean);
    else
      std::printf(" none\n");
  }
  std::printf("  callback: p50 %.1f us, p99 %.1f us, max %.1f us = %.3f / %.3f / %.3f of the period; %zu callbacks\n",
              tl.p50, tl.p99, tl.max_us, pus > 0 ? tl.p50 / pus : 0.0, pus > 0 ? tl.p99 / pus : 0.0,
              pus > 0 ? tl.max_us / pus : 0.0, r.callback_us.size());
  std::printf(
      "  xruns %llu, watchdog resets %u, non-finite outputs %llu, non-finite inputs %llu, silent-input events %llu, "
      "dropped records %llu\n",
      static_cast<unsigned long long>(r.xruns), r.watchdog_resets, static_cast<unsigned long long>(r.nonfinite_outputs),
      static_cast<unsigned long long>(r.nonfinite_inputs), static_cast<unsigned long long>(r.silent_events),
      static_cast<unsigned long long>(r.dropped_records));
  if (r.limited_outputs)
    std::printf("  loudspeaker samples limited to +-%.3g (filter.output_limit): %llu\n", r.output_limit,
                static_cast<unsigned long long>(r.limited_outputs));
  std::printf("  divergence recoveries %zu%s; steps at the end: mu_fast %.4g, mu_slow %.4g (loop delay %zu samples)\n",
              r.recoveries, r.gave_up ? " (then ANC left off)" : "", r.mu_fast, r.mu_slow, r.loop_delay);
}

std::string live_summary_json(const LiveResult& r) {
  const LiveTotals tl = totals(r);
  Json js;
  js["schema"] = kReportSchema;
  js["version"] = kVersion;
  js["ok"] = r.exit_code == 0;
  js["stop_reason"] = r.stop_reason;
  js["seconds"] = json_number(r.t_end);
  js["sample_rate"] = json_number(r.rate);
  js["nodes"] = r.nodes;
  js["period"] = r.period;
  js["period_us"] = json_number(tl.period_us);
  js["attenuation_db"] = json_array(tl.all.att);
  js["total_attenuation_db"] = json_number(tl.all.total);
  js["tail_seconds_all"] = json_number(static_cast<double>(tl.all.rows) * r.row_s);
  js["attenuation_xrun_free_db"] = tl.clean.rows ? json_array(tl.clean.att) : Json(nullptr);
  js["total_attenuation_xrun_free_db"] = tl.clean.rows ? json_number(tl.clean.total, "%f") : Json(nullptr);
  js["tail_seconds_xrun_free"] = json_number(static_cast<double>(tl.clean.rows) * r.row_s);
  js["tail_seconds_silent"] = json_number(static_cast<double>(tl.void_rows) * r.row_s);
  js["callback_us"] = {{"p50", json_number(tl.p50)},
                       {"p99", json_number(tl.p99)},
                       {"max", json_number(tl.max_us)},
                       {"count", r.callback_us.size()}};
  js["xruns"] = r.xruns;
  js["watchdog_resets"] = r.watchdog_resets;
  js["nonfinite_outputs"] = r.nonfinite_outputs;
  js["nonfinite_inputs"] = r.nonfinite_inputs;
  js["output_limit"] = json_number(r.output_limit);
  js["limited_outputs"] = r.limited_outputs;
  js["silent_events"] = r.silent_events;
  js["divergence_records"] = r.divergences;
  js["recoveries"] = r.recoveries;
  js["supervisor_gave_up"] = r.gave_up;
  js["mu_fast"] = json_number(r.mu_fast);
  js["mu_slow"] = json_number(r.mu_slow);
  js["loop_delay"] = r.loop_delay;
  return json_text(js);
}

}  // namespace anc::cli
