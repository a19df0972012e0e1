// SPDX-License-Identifier: Apache-2.0
#include "core/io/io_util.h"

#include <cstdio>
#include <filesystem>
#include <limits>

#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "tests/testing/status_matchers.h"

namespace meshadapt::io {
namespace {

using ::meshadapt::testing::StatusIs;
constexpr auto kInvalid = absl::StatusCode::kInvalidArgument;

TEST(TextCursorTest, TokensNumbersAndLines) {
  TextCursor c("a 12\n  -3.5e2 +7\n\nlast", "f.txt");
  EXPECT_EQ(c.NextToken(), "a");
  int64_t i = 0;
  ASSERT_OK(c.NextInt(&i, "count"));
  EXPECT_EQ(i, 12);
  double d = 0;
  ASSERT_OK(c.NextDouble(&d, "x"));
  EXPECT_EQ(d, -350.0);
  ASSERT_OK(c.NextDouble(&d, "y"));
  EXPECT_EQ(d, 7.0);
  EXPECT_EQ(c.PeekToken(), "last");
  EXPECT_THAT(c.NextInt(&i, "number of cells"),
              StatusIs(kInvalid, "f.txt:4: expected number of cells (an integer), found 'last'"));
  EXPECT_TRUE(c.AtEnd());
  EXPECT_THAT(c.NextDouble(&d, "z"), StatusIs(kInvalid, "f.txt:4: file ends where z (a number) was expected"));
}

TEST(TextCursorTest, RejectsPartialNumbersAndOverflow) {
  TextCursor c("12abc 1e999 99999999999999999999", "g");
  int64_t i;
  double d;
  EXPECT_THAT(c.NextInt(&i, "tag"), StatusIs(kInvalid, "found '12abc'"));
  EXPECT_THAT(c.NextDouble(&d, "x"), StatusIs(kInvalid, "out of range"));
  EXPECT_THAT(c.NextInt(&i, "tag"), StatusIs(kInvalid, "expected tag"));
}

TEST(TextCursorTest, ExpectAndRestOfLine) {
  TextCursor c("$Nodes\r\nhello world\r\n$End", "h");
  ASSERT_OK(c.Expect("$Nodes"));
  c.RestOfLine();
  EXPECT_EQ(c.RestOfLine(), "hello world");
  EXPECT_THAT(c.Expect("$EndNodes"), StatusIs(kInvalid, "h:3: expected '$EndNodes', found '$End'"));
  EXPECT_THAT(c.Expect("x"), StatusIs(kInvalid, "found end of file"));
}

TEST(BinaryCursorTest, ReadsSwapsAndReportsOffsets) {
  const char bytes[] = {1, 0, 0, 0, 0, 0, 0, 2, 9};
  BinaryCursor little(absl::string_view(bytes, sizeof bytes), "b.bin");
  int32_t x = 0;
  ASSERT_OK(little.Read(&x, "endianness"));
  EXPECT_EQ(x, 1);
  BinaryCursor big(absl::string_view(bytes + 4, 5), "b.bin", 0, /*swap=*/true);
  ASSERT_OK(big.Read(&x, "tag"));
  EXPECT_EQ(x, 2);
  int64_t y;
  EXPECT_THAT(big.Read(&y, "node tags"),
              StatusIs(kInvalid, "b.bin: byte offset 4: file ends inside node tags: need 8 bytes, 1 left"));
  // A huge count must fail before anything is allocated or copied.
  EXPECT_THAT(big.ReadArray(&y, std::numeric_limits<size_t>::max() / 2, "coords"), StatusIs(kInvalid, "coords"));
  EXPECT_THAT(big.Skip(2, "padding"), StatusIs(kInvalid, "padding"));
}

TEST(FileBytesTest, MapsRegularFilesAndReadsEmptyOnes) {
  const std::string path = (std::filesystem::temp_directory_path() / "meshadapt_file_bytes_test.txt").string();
  ASSERT_OK(WriteFileBytes(path, "hello\0world"));
  ASSERT_OK(WriteFileBytes(path, absl::string_view("hello\0world", 11)));
  ASSERT_OK_AND_ASSIGN(FileBytes bytes, FileBytes::Open(path));
  EXPECT_EQ(bytes.view(), absl::string_view("hello\0world", 11));
  FileBytes moved = std::move(bytes);
  EXPECT_EQ(moved.view().size(), 11u);
  ASSERT_OK(WriteFileBytes(path, ""));
  ASSERT_OK_AND_ASSIGN(FileBytes empty, FileBytes::Open(path));
  EXPECT_TRUE(empty.view().empty());
  std::filesystem::remove(path);
  EXPECT_THAT(FileBytes::Open(path), StatusIs(absl::StatusCode::kNotFound, "cannot open"));
}

TEST(NodeTagMapTest, ContiguousSparseAndHuge) {
  ASSERT_OK_AND_ASSIGN(NodeTagMap contiguous, NodeTagMap::Build({5, 6, 7}));
  EXPECT_EQ(contiguous.Find(5), 0);
  EXPECT_EQ(contiguous.Find(7), 2);
  EXPECT_EQ(contiguous.Find(8), core::kNone);
  EXPECT_EQ(contiguous.Find(4), core::kNone);
  ASSERT_OK_AND_ASSIGN(NodeTagMap sparse, NodeTagMap::Build({10, 3, 7}));
  EXPECT_EQ(sparse.Find(3), 1);
  EXPECT_EQ(sparse.Find(10), 0);
  EXPECT_EQ(sparse.Find(4), core::kNone);
  EXPECT_EQ(sparse.Find(1000), core::kNone);
  ASSERT_OK_AND_ASSIGN(NodeTagMap huge, NodeTagMap::Build({int64_t{1} << 50, 1, -4}));
  EXPECT_EQ(huge.Find(int64_t{1} << 50), 0);
  EXPECT_EQ(huge.Find(-4), 2);
  EXPECT_EQ(huge.Find(0), core::kNone);
  EXPECT_THAT(NodeTagMap::Build({1, 3, 3}), StatusIs(kInvalid, "node tag 3 is defined twice"));
  EXPECT_THAT(NodeTagMap::Build({1, int64_t{1} << 40, 1}), StatusIs(kInvalid, "node tag 1 is defined twice"));
}

}  // namespace
}  // namespace meshadapt::io
