// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* A small persistent thread pool for splitting one frame into bands (n-threads). The calling
 * (streaming) thread does band 0 itself; helpers wait on a condition variable between frames,
 * so a frame costs two wake-ups per helper, not a thread creation. */
#pragma once

#include <condition_variable>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace polarmap {

class BandPool {
 public:
  BandPool() = default;
  ~BandPool() { resize(1); }
  BandPool(const BandPool &) = delete;
  BandPool &operator=(const BandPool &) = delete;

  int size() const { return int(helpers_.size()) + 1; }

  /* Total threads including the caller (>= 1). Not concurrent with run(). */
  void resize(int threads) {
    if (threads < 1) threads = 1;
    if (threads == size()) return;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      quit_ = true;
      ++generation_;
    }
    wake_.notify_all();
    for (std::thread &t : helpers_) t.join();
    helpers_.clear();
    quit_ = false;
    /* Helpers start from the current generation, so a run() right after resize() is seen. */
    const unsigned long start = generation_;
    for (int i = 1; i < threads; ++i)
      helpers_.emplace_back([this, i, start] { loop(i, start); });
  }

  /* Runs band(k) for k in [0, size()) and returns when all are done. */
  void run(const std::function<void(int)> &band) {
    if (helpers_.empty()) {
      band(0);
      return;
    }
    {
      std::lock_guard<std::mutex> lock(mutex_);
      job_ = &band;
      pending_ = int(helpers_.size());
      ++generation_;
    }
    wake_.notify_all();
    band(0);
    std::unique_lock<std::mutex> lock(mutex_);
    done_.wait(lock, [this] { return pending_ == 0; });
    job_ = nullptr;
  }

 private:
  void loop(int index, unsigned long seen) {
    while (true) {
      const std::function<void(int)> *job = nullptr;
      {
        std::unique_lock<std::mutex> lock(mutex_);
        wake_.wait(lock, [&] { return generation_ != seen; });
        seen = generation_;
        if (quit_) return;
        job = job_;
      }
      if (job) (*job)(index);
      std::lock_guard<std::mutex> lock(mutex_);
      if (--pending_ == 0) done_.notify_one();
    }
  }

  std::vector<std::thread> helpers_;
  std::mutex mutex_;
  std::condition_variable wake_, done_;
  const std::function<void(int)> *job_ = nullptr;
  unsigned long generation_ = 0;
  int pending_ = 0;
  bool quit_ = false;
};

}  // namespace polarmap
