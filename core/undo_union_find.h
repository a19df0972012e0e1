// SPDX-License-Identifier: Apache-2.0
// Union-find with an undo log and member lists: a batch of node merges can be checked and rolled back
// exactly (no path compression, so undo is a pop of the log).
#ifndef MESHADAPT_CORE_UNDO_UNION_FIND_H_
#define MESHADAPT_CORE_UNDO_UNION_FIND_H_

#include <numeric>
#include <utility>
#include <vector>

#include "core/ids.h"

namespace meshadapt::core {


class UndoableUnionFind {
 public:
  explicit UndoableUnionFind(Id n) : parent_(n), members_(n) {
    std::iota(parent_.begin(), parent_.end(), 0);
    for (Id v = 0; v < n; ++v) members_[v] = {v};
  }
  Id Find(Id v) const {
    while (parent_[v] != v) v = parent_[v];
    return v;
  }
  const std::vector<Id>& Members(Id root) const { return members_[root]; }
  void Union(Id a, Id b) {
    a = Find(a);
    b = Find(b);
    if (a == b) return;
    if (members_[a].size() < members_[b].size() || (members_[a].size() == members_[b].size() && b < a)) std::swap(a, b);
    parent_[b] = a;
    log_.push_back({a, b, members_[a].size()});
    members_[a].insert(members_[a].end(), members_[b].begin(), members_[b].end());
  }
  size_t Mark() const { return log_.size(); }
  void Undo(size_t mark) {
    while (log_.size() > mark) {
      const Entry e = log_.back();
      log_.pop_back();
      members_[e.a].resize(e.size_before);
      parent_[e.b] = e.b;
    }
  }

 private:
  struct Entry {
    Id a, b;
    size_t size_before;
  };
  std::vector<Id> parent_;
  std::vector<std::vector<Id>> members_;
  std::vector<Entry> log_;
};


}  // namespace meshadapt::core

#endif  // MESHADAPT_CORE_UNDO_UNION_FIND_H_
