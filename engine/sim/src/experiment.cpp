// SPDX-License-Identifier: Apache-2.0
// The experiment runner common to E1 and E3: trials averaged on worker
// threads (each trial its own random stream, so the result does not depend
// on the thread count), steady-state means and the curve table.
#include "anc/sim/experiment.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <map>
#include <mutex>
#include <stdexcept>
#include <system_error>
#include <thread>

namespace anc::experiment {
namespace {

std::size_t resolve_threads(std::size_t threads, std::size_t trials) {
  if (threads == 0) threads = std::max(1u, std::thread::hardware_concurrency());
  return std::max<std::size_t>(1, std::min(threads, trials));
}

}  // namespace

std::vector<double> mean_over_trials(std::size_t trials, std::size_t threads, std::size_t size,
                                     const std::function<void(std::uint64_t, std::span<double>)>& trial_fn,
                                     const Progress& progress) {
  if (trials == 0) throw std::invalid_argument("experiment: --trials must be >= 1");
  const std::size_t workers = resolve_threads(threads, trials);
  std::vector<double> sum(size, 0.0);
  // Finished trials wait in `pending` until every earlier trial is summed.
  std::map<std::uint64_t, std::vector<double>> pending;
  std::uint64_t next_to_sum = 0;
  std::size_t done = 0;
  std::mutex mutex;
  std::atomic<std::uint64_t> next_trial{0};
  std::exception_ptr failure;
  std::atomic<bool> failed{false};

  auto worker = [&] {
    for (;;) {
      const std::uint64_t t = next_trial.fetch_add(1);
      if (t >= trials || failed.load()) return;
      std::vector<double> out(size, 0.0);
      try {
        trial_fn(t, out);
      } catch (...) {
        std::lock_guard lock(mutex);
        if (!failure) failure = std::current_exception();
        failed = true;
        return;
      }
      std::lock_guard lock(mutex);
      pending.emplace(t, std::move(out));
      for (auto it = pending.find(next_to_sum); it != pending.end(); it = pending.find(next_to_sum)) {
        for (std::size_t i = 0; i < size; ++i) sum[i] += it->second[i];
        pending.erase(it);
        ++next_to_sum;
      }
      ++done;
      if (progress) progress(done, trials);
    }
  };
  // A worker thread that cannot be created (thread or memory limits) is not
  // an error: the trials run on the threads there are (the results do not
  // depend on the count), the calling thread at least.
  std::vector<std::thread> pool;
  for (std::size_t i = 1; i < workers; ++i) {
    try {
      pool.emplace_back(worker);
    } catch (const std::system_error&) {
      break;
    }
  }
  worker();
  for (auto& th : pool) th.join();
  if (failure) std::rethrow_exception(failure);
  const double inv = 1.0 / static_cast<double>(trials);
  for (double& v : sum) v *= inv;
  return sum;
}

double steady_state(std::span<const double> curve, double fraction) {
  if (curve.empty()) return 0.0;
  const auto tail = std::clamp<std::size_t>(
      static_cast<std::size_t>(std::ceil(fraction * static_cast<double>(curve.size()))), 1, curve.size());
  double acc = 0.0;
  for (std::size_t i = curve.size() - tail; i < curve.size(); ++i) acc += curve[i];
  return acc / static_cast<double>(tail);
}

const std::vector<double>& Curves::at(const std::string& name) const {
  for (std::size_t i = 0; i < names.size(); ++i)
    if (names[i] == name) return values[i];
  throw std::invalid_argument("experiment: no curve named '" + name + "'");
}

const char* to_string(Kernel k) {
  switch (k) {
    case Kernel::f64:
      return "f64";
    case Kernel::f32:
      return "f32";
    case Kernel::q15:
      return "q15";
  }
  return "?";
}

bool kernel_available(Kernel) { return true; }

}  // namespace anc::experiment
