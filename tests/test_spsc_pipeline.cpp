// SPDX-License-Identifier: Apache-2.0
// The lock-free SPSC queue and the streaming pipeline under stress: two (or
// three) threads, every item arrives once, in order, none lost, none
// duplicated. tools/test also runs this binary under ThreadSanitizer.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdint>
#include <stdexcept>
#include <thread>
#include <vector>

#include "anc/io/stream_pipeline.hpp"
#include "anc/platform/spsc_queue.hpp"

namespace {

// An item wider than one word, so a torn read would show as a bad checksum.
struct Item {
  std::uint64_t seq;
  std::uint64_t twice;
  std::uint64_t check;
};

Item make_item(std::uint64_t i) { return {i, 2 * i, i ^ 0x9e3779b97f4a7c15ull}; }

void stress(std::size_t capacity, std::uint64_t count) {
  anc::platform::SpscQueue<Item> q(capacity);
  std::thread producer([&] {
    for (std::uint64_t i = 0; i < count; ++i) {
      const Item it = make_item(i);
      while (!q.try_push(it)) std::this_thread::yield();
    }
  });
  std::uint64_t expected = 0, bad = 0;
  while (expected < count) {
    Item it{};
    if (!q.try_pop(it)) {
      std::this_thread::yield();
      continue;
    }
    // Order, no loss, no duplication: the sequence is exactly 0, 1, 2, ...
    if (it.seq != expected || it.twice != 2 * expected || it.check != (expected ^ 0x9e3779b97f4a7c15ull)) ++bad;
    expected = it.seq + 1;
  }
  producer.join();
  Item extra{};
  EXPECT_FALSE(q.try_pop(extra)) << "an item arrived twice";
  EXPECT_EQ(bad, 0u);
  EXPECT_EQ(expected, count);
}

TEST(SpscQueue, CapacityRoundsUpToAPowerOfTwoAndRefusesWhenFull) {
  anc::platform::SpscQueue<int> q(5);
  EXPECT_EQ(q.capacity(), 8u);
  for (int i = 0; i < 8; ++i) EXPECT_TRUE(q.try_push(i));
  EXPECT_FALSE(q.try_push(99));
  int v = -1;
  for (int i = 0; i < 8; ++i) {
    ASSERT_TRUE(q.try_pop(v));
    EXPECT_EQ(v, i);
  }
  EXPECT_FALSE(q.try_pop(v));
}

TEST(SpscQueue, StressTinyRing) { stress(2, 200000); }
TEST(SpscQueue, StressSmallRing) { stress(16, 300000); }
TEST(SpscQueue, StressLargeRing) { stress(1024, 300000); }

/// Reader: a counting signal in blocks of uneven length; process: out = 3·in
/// + channel; writer: checks the stream is the whole signal, in order.
void pipeline_stream(std::size_t block, std::size_t depth, std::size_t total, std::size_t channels) {
  anc::PipelineShape shape;
  shape.in_channels = channels;
  shape.out_channels = channels;
  shape.block_frames = block;
  shape.depth = depth;
  anc::StreamPipeline<std::int64_t> pipe(shape);
  std::size_t produced = 0, consumed = 0, bad = 0, step = 0;
  std::uint64_t last_monitor = 0;
  bool monitor_decreased = false;
  const auto read = [&](anc::PipelineBlock<std::int64_t>& b) {
    // Uneven lengths 1..block, so blocks are partly filled.
    const std::size_t want = std::min(total - produced, 1 + (step++ * 7919) % block);
    for (std::size_t c = 0; c < channels; ++c)
      for (std::size_t i = 0; i < want; ++i) b.in[c * b.stride + i] = static_cast<std::int64_t>(produced + i);
    produced += want;
    return want;
  };
  const auto process = [&](anc::PipelineBlock<std::int64_t>& b) {
    for (std::size_t c = 0; c < channels; ++c)
      for (std::size_t i = 0; i < b.frames; ++i)
        b.out[c * b.stride + i] = 3 * b.in[c * b.stride + i] + static_cast<std::int64_t>(c);
  };
  const auto write = [&](const anc::PipelineBlock<std::int64_t>& b) {
    for (std::size_t c = 0; c < channels; ++c)
      for (std::size_t i = 0; i < b.frames; ++i)
        bad += b.out[c * b.stride + i] != static_cast<std::int64_t>(3 * (consumed + i) + c);
    consumed += b.frames;
  };
  const auto monitor = [&](std::uint64_t done) {
    monitor_decreased = monitor_decreased || done < last_monitor;
    last_monitor = done;
  };
  pipe.run(read, process, write, monitor, nullptr, std::chrono::milliseconds(1));
  EXPECT_EQ(consumed, total);
  EXPECT_EQ(bad, 0u);
  EXPECT_EQ(last_monitor, total);
  EXPECT_FALSE(monitor_decreased);
}

TEST(StreamPipeline, DeliversEveryFrameInOrder) {
  pipeline_stream(64, 8, 500000, 3);
  pipeline_stream(1, 2, 20000, 1);
  pipeline_stream(7, 3, 100003, 2);
}

TEST(StreamPipeline, EmptyStream) { pipeline_stream(16, 4, 0, 2); }

TEST(StreamPipeline, RunsTwiceOnTheSameBlocks) {
  anc::StreamPipeline<float> pipe({1, 1, 8, 2});
  for (int rep = 0; rep < 2; ++rep) {
    std::size_t left = 100, got = 0;
    pipe.run(
        [&](anc::PipelineBlock<float>&) {
          const std::size_t n = std::min<std::size_t>(left, 8);
          left -= n;
          return n;
        },
        [](anc::PipelineBlock<float>&) {}, [&](const anc::PipelineBlock<float>& b) { got += b.frames; },
        [](std::uint64_t) {});
    EXPECT_EQ(got, 100u);
  }
}

TEST(StreamPipeline, AnErrorInAnyStageStopsAllAndIsRethrown) {
  for (int stage = 0; stage < 3; ++stage) {
    anc::StreamPipeline<float> pipe({1, 1, 4, 4});
    int blocks = 0;
    const auto boom = [&](int s) {
      if (s == stage && ++blocks == 50) throw std::runtime_error("stage " + std::to_string(s));
    };
    try {
      pipe.run(
          [&](anc::PipelineBlock<float>&) {
            boom(0);
            return std::size_t{4};
          },  // endless stream
          [&](anc::PipelineBlock<float>&) { boom(1); }, [&](const anc::PipelineBlock<float>&) { boom(2); },
          [](std::uint64_t) {});
      ADD_FAILURE() << "no exception from stage " << stage;
    } catch (const std::runtime_error& e) {
      EXPECT_EQ(std::string(e.what()), "stage " + std::to_string(stage));
    }
  }
}

TEST(StreamPipeline, CancelStopsAnEndlessStream) {
  anc::StreamPipeline<float> pipe({1, 1, 4, 4});
  std::atomic<bool> cancel{false};
  std::atomic<int> written{0};
  EXPECT_THROW(pipe.run([&](anc::PipelineBlock<float>&) { return std::size_t{4}; }, [](anc::PipelineBlock<float>&) {},
                        [&](const anc::PipelineBlock<float>&) {
                          if (++written == 100) cancel.store(true);
                        },
                        [](std::uint64_t) {}, &cancel, std::chrono::milliseconds(1)),
               anc::PipelineCancelled);
  EXPECT_GE(written.load(), 100);
}

}  // namespace
