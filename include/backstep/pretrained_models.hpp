// Floor 5 (configure time): adaptive-nn's pre-trained direct models, kept
// for the runs that drive the same robot. Pre-training (an identification
// run of the plant and passes of SGD over it, ≈40 ms) depends only on the
// robot, its wheel loop and the excitation, not on the trajectory, the gains
// or the sensors: a study of many runs of a few robots, a Python loop of
// simulate() calls and the test suite pay it once a robot. Training is
// deterministic, so a kept model is the model a new training would give.
#pragma once

#include <cstddef>
#include <list>
#include <memory>
#include <mutex>
#include <string>
#include <utility>

#include "backstep/direct_model.hpp"
#include "backstep/identification.hpp"

namespace backstep {

/// A direct model as its pre-training left it, and that training's report.
template <class Scalar>
struct PretrainedModel {
  DirectModel<Scalar> model;    ///< the trained model (each controller takes a copy and learns on)
  IdentificationReport report;  ///< samples, errors before and after, epochs
};

/// The pre-trained models by key (the bytes of everything the training
/// reads), least recently used dropped first. Thread-safe: two threads
/// asking for a missing key may both train it, which gives equal models.
template <class Scalar>
class PretrainedModelCache {
 public:
  /// A kept model, shared: it stays valid after the cache drops or clears it.
  using Entry = std::shared_ptr<const PretrainedModel<Scalar>>;

  /// At most `capacity` models (≈2 kB each).
  explicit PretrainedModelCache(std::size_t capacity = 256) : capacity_(capacity) {}

  /// The model under `key`; when absent, `train()` (returning a
  /// PretrainedModel, called without the lock held) makes it and it is kept.
  template <class Train>
  Entry get(const std::string& key, Train&& train) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      for (auto it = entries_.begin(); it != entries_.end(); ++it)
        if (it->first == key) {
          entries_.splice(entries_.begin(), entries_, it);
          return it->second;
        }
    }
    Entry made = std::make_shared<const PretrainedModel<Scalar>>(train());
    std::lock_guard<std::mutex> lock(mutex_);
    ++trainings_;
    entries_.emplace_front(key, made);
    if (entries_.size() > capacity_) entries_.pop_back();
    return made;
  }

  /// Forget every kept model (memory; tests that count trainings).
  void clear() {
    std::lock_guard<std::mutex> lock(mutex_);
    entries_.clear();
  }

  /// Models trained through this cache since it was made (cleared ones included).
  long trainings() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return trainings_;
  }

  /// Models kept now.
  std::size_t size() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return entries_.size();
  }

 private:
  std::size_t capacity_;
  mutable std::mutex mutex_;
  std::list<std::pair<std::string, Entry>> entries_;  // most recently used first
  long trainings_ = 0;
};

/// The process's cache of pre-trained models in Scalar (one for each scalar type).
template <class Scalar>
PretrainedModelCache<Scalar>& pretrained_models() {
  static PretrainedModelCache<Scalar> cache;
  return cache;
}

}  // namespace backstep
