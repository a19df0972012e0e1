// SPDX-License-Identifier: Apache-2.0
#include "core/csr.h"

#include "gtest/gtest.h"

namespace meshadapt::core {
namespace {

TEST(CsrTest, InvertMapEmpty) {
  const Csr csr = InvertMap({}, 0);
  EXPECT_EQ(csr.offsets, std::vector<Id>({0}));
  EXPECT_TRUE(csr.values.empty());
}

TEST(CsrTest, InvertMapGroupsItemsInIncreasingOrderAndSkipsNone) {
  const std::vector<Id> item2row = {2, 0, kNone, 2, 0, 1};
  const Csr csr = InvertMap(item2row, 4);
  EXPECT_EQ(csr.offsets, std::vector<Id>({0, 2, 3, 5, 5}));
  EXPECT_EQ(csr.values, std::vector<Id>({1, 4, 5, 0, 3}));
  EXPECT_EQ(csr.nrows(), 4);
  EXPECT_EQ(std::vector<Id>(csr.row(2).begin(), csr.row(2).end()), std::vector<Id>({0, 3}));
  EXPECT_TRUE(csr.row(3).empty());
}

}  // namespace
}  // namespace meshadapt::core
