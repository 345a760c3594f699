// SPDX-License-Identifier: GPL-2.0-only
// The break log: this rank's bond failures that some reader (a compute tbbm/breaks, by its
// ID) has not read yet.  Breaks are numbered from 0 in the order they are recorded; each
// reader has a cursor (the number of the first break it has not read), and what every reader
// has passed is dropped, so nothing is kept without a reader.  No LAMMPS types: the record
// type is a template parameter and the readers' liveness a predicate.
#ifndef TBBM_BREAK_LOG_H
#define TBBM_BREAK_LOG_H

#include <algorithm>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace tbbm {

template <class Record> class BreakLog {
 public:
  // the number one past the last break recorded
  std::int64_t end() const { return first_ + (std::int64_t) kept_.size(); }
  // break number n (first() <= n < end())
  const Record &number(std::int64_t n) const { return kept_[n - first_]; }
  std::int64_t first() const { return first_; }
  std::size_t kept() const { return kept_.size(); }
  std::size_t bytes() const { return kept_.capacity() * sizeof(Record); }

  // record a break: kept for the readers, only counted without any
  void record(const Record &r)
  {
    if (readers_.empty())
      first_++;
    else
      kept_.push_back(r);
  }

  // reader `id` has read every break before `cursor`
  void set_reader(const std::string &id, std::int64_t cursor)
  {
    readers_[id] = cursor;
    trim();
  }

  // forget the readers `alive(id)` is false for (a deleted compute), then trim
  template <class Alive> void prune(Alive alive)
  {
    for (auto it = readers_.begin(); it != readers_.end();)
      if (alive(it->first))
        ++it;
      else
        it = readers_.erase(it);
    trim();
  }

  bool has_readers() const { return !readers_.empty(); }

 private:
  std::vector<Record> kept_;    // breaks numbered first_, first_ + 1, ...
  std::int64_t first_ = 0;
  std::map<std::string, std::int64_t> readers_;

  // drop the breaks every reader has passed (all of them when there is no reader)
  void trim()
  {
    std::int64_t least = end();
    for (const auto &r : readers_) least = std::min(least, r.second);
    if (least > first_) {
      kept_.erase(kept_.begin(), kept_.begin() + (least - first_));
      first_ = least;
    }
  }
};

}    // namespace tbbm

#endif
