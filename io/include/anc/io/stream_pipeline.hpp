// SPDX-License-Identifier: Apache-2.0
// Streaming three-stage pipeline: reader thread -> processing thread ->
// writer thread, connected by lock-free SPSC rings of preallocated blocks.
//
// The offline shape of the engine (used by `anc process`), file-agnostic: the
// stages are callables. All blocks are allocated at construction, so memory
// is flat in the stream length. Blocks circulate through three rings, each
// with exactly one producer and one consumer:
//
//     free --(reader fills)--> filled --(process)--> done --(writer)--> free
//
// A block with frames == 0 marks the end of the stream. Decoding, processing
// and encoding overlap; the rings carry block indices only.
//
// Waiting: no locks or condition variables. A stage that finds its input ring
// empty (or the free ring exhausted) spins briefly, then yields, then sleeps
// with a growing back-off (at most 1 ms), so an idle stage costs little CPU.
// The processing stage itself (e.g. Engine::process) is called with no lock
// held and never waits inside a block.
//
// Errors: an exception in any stage stops all three; run() rethrows the first
// one after joining every thread. A cancel flag stops the stream the same way
// (run() then throws PipelineCancelled).
#pragma once

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <stdexcept>
#include <thread>
#include <vector>

#include "anc/platform/spsc_queue.hpp"

namespace anc {

struct PipelineShape {
  std::size_t in_channels = 1;
  std::size_t out_channels = 1;
  std::size_t block_frames = 64;  // capacity of each block
  std::size_t depth = 8;          // blocks in flight (>= 2)
};

struct PipelineCancelled : std::runtime_error {
  PipelineCancelled() : std::runtime_error("cancelled") {}
};

/// One block: planar channels, channel c of `in` at in + c·stride.
template <class S>
struct PipelineBlock {
  std::size_t frames = 0;  // valid frames; 0 = end of stream
  std::size_t stride = 0;  // = block capacity
  S* in = nullptr;
  S* out = nullptr;
};

template <class S>
class StreamPipeline {
 public:
  explicit StreamPipeline(const PipelineShape& shape)
      : shape_(shape),
        in_storage_(std::max<std::size_t>(shape.depth, 2) * shape.in_channels * shape.block_frames),
        out_storage_(std::max<std::size_t>(shape.depth, 2) * shape.out_channels * shape.block_frames),
        blocks_(std::max<std::size_t>(shape.depth, 2)),
        free_(blocks_.size()),
        filled_(blocks_.size()),
        done_(blocks_.size()) {
    if (shape.block_frames == 0) throw std::invalid_argument("pipeline: block_frames must be >= 1");
    for (std::size_t b = 0; b < blocks_.size(); ++b) {
      blocks_[b].stride = shape.block_frames;
      blocks_[b].in = in_storage_.data() + b * shape.in_channels * shape.block_frames;
      blocks_[b].out = out_storage_.data() + b * shape.out_channels * shape.block_frames;
    }
  }
  StreamPipeline(const StreamPipeline&) = delete;
  StreamPipeline& operator=(const StreamPipeline&) = delete;

  const PipelineShape& shape() const noexcept { return shape_; }

  /// Runs the stream to its end.
  ///   read(PipelineBlock&)          reader thread: fill `in`, return frames (0 = end)
  ///   process(PipelineBlock&)       processing thread: `in` -> `out`
  ///   write(const PipelineBlock&)   writer thread
  ///   monitor(frames_written)       calling thread, about every `tick` until the end
  /// Each callable runs on exactly one thread. Rethrows the first exception.
  template <class Read, class Process, class Write, class Monitor>
  void run(Read&& read, Process&& process, Write&& write, Monitor&& monitor, const std::atomic<bool>* cancel = nullptr,
           std::chrono::milliseconds tick = std::chrono::milliseconds(100)) {
    stop_.store(false);
    finished_.store(false);
    failed_once_.store(false);
    written_.store(0);
    error_ = nullptr;
    for (std::uint32_t b = 0; b < blocks_.size(); ++b) (void)free_.try_push(b);
    cancel_ = cancel;

    std::thread reader([&] {
      guarded([&] {
        for (;;) {
          std::uint32_t b = 0;
          if (!pop_wait(free_, b)) return;
          PipelineBlock<S>& blk = blocks_[b];
          const std::size_t frames = read(blk);
          if (frames > shape_.block_frames) throw std::logic_error("pipeline: reader overfilled a block");
          blk.frames = frames;
          // After the push the block belongs to the next stage: use the local copy.
          (void)filled_.try_push(b);  // cannot fail: capacity >= number of blocks
          if (frames == 0) return;
        }
      });
    });
    std::thread processor([&] {
      guarded([&] {
        for (;;) {
          std::uint32_t b = 0;
          if (!pop_wait(filled_, b)) return;
          PipelineBlock<S>& blk = blocks_[b];
          const std::size_t frames = blk.frames;
          if (frames) process(blk);
          (void)done_.try_push(b);
          if (frames == 0) return;
        }
      });
    });
    std::thread writer([&] {
      guarded([&] {
        for (;;) {
          std::uint32_t b = 0;
          if (!pop_wait(done_, b)) return;
          const PipelineBlock<S>& blk = blocks_[b];
          if (blk.frames == 0) {
            finished_.store(true, std::memory_order_release);
            return;
          }
          write(blk);
          written_.fetch_add(blk.frames, std::memory_order_relaxed);
          (void)free_.try_push(b);  // last touch of blk
        }
      });
    });

    // The calling thread only watches (progress), so it never delays a stage.
    while (!finished_.load(std::memory_order_acquire) && !stop_.load(std::memory_order_acquire)) {
      if (cancel_ && cancel_->load(std::memory_order_relaxed)) stop_.store(true);
      monitor(written_.load(std::memory_order_relaxed));
      sleep_until_tick(tick);
    }
    reader.join();
    processor.join();
    writer.join();
    // Leave the rings empty for another run().
    std::uint32_t b = 0;
    while (free_.try_pop(b) || filled_.try_pop(b) || done_.try_pop(b)) {
    }
    if (error_) std::rethrow_exception(error_);
    if (!finished_.load()) throw PipelineCancelled();
    monitor(written_.load());
  }

 private:
  template <class F>
  void guarded(F&& f) noexcept {
    try {
      f();
    } catch (...) {
      bool expected = false;
      if (failed_once_.compare_exchange_strong(expected, true)) error_ = std::current_exception();
      stop_.store(true, std::memory_order_release);
    }
  }

  /// Pops with back-off; false when the pipeline is stopping.
  bool pop_wait(platform::SpscQueue<std::uint32_t>& q, std::uint32_t& b) {
    for (unsigned spins = 0;; ++spins) {
      // Checked before every pop, so a stream that never waits still stops.
      if (stop_.load(std::memory_order_acquire)) return false;
      if (cancel_ && cancel_->load(std::memory_order_relaxed)) {
        stop_.store(true, std::memory_order_release);
        return false;
      }
      if (q.try_pop(b)) return true;
      if (spins < 64) continue;
      if (spins < 128) {
        std::this_thread::yield();
        continue;
      }
      const auto us = std::min<unsigned>(1000, 10u << std::min<unsigned>((spins - 128) / 8, 7));
      std::this_thread::sleep_for(std::chrono::microseconds(us));
    }
  }

  void sleep_until_tick(std::chrono::milliseconds tick) {
    // Wake early when the stream ends so short files do not wait a whole tick.
    const auto until = std::chrono::steady_clock::now() + tick;
    while (std::chrono::steady_clock::now() < until) {
      if (finished_.load(std::memory_order_acquire) || stop_.load(std::memory_order_acquire)) return;
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
  }

  PipelineShape shape_;
  std::vector<S> in_storage_, out_storage_;
  std::vector<PipelineBlock<S>> blocks_;
  platform::SpscQueue<std::uint32_t> free_, filled_, done_;
  std::atomic<bool> stop_{false}, finished_{false}, failed_once_{false};
  std::atomic<std::uint64_t> written_{0};
  std::exception_ptr error_;
  const std::atomic<bool>* cancel_ = nullptr;
};

}  // namespace anc
