// SPDX-License-Identifier: Apache-2.0
// Shared parsing machinery for the readers: whole-file I/O, a text cursor that reports file:line, a binary
// cursor that reports byte offsets, and a map from a file's node tags to dense node ids.
#ifndef MESHADAPT_CORE_IO_IO_UTIL_H_
#define MESHADAPT_CORE_IO_IO_UTIL_H_

#include <cstdint>
#include <cstring>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/string_view.h"
#include "core/ids.h"

namespace meshadapt::io {

// Whole file in one read: NOT_FOUND if it cannot be opened, INTERNAL on a read error.
absl::StatusOr<std::string> ReadFileBytes(const std::string& path);

// A file's bytes, memory-mapped for regular files (no copy and no zero-filled buffer: reading a 100 MB
// mesh this way is about 3x faster than into a string), read into memory otherwise (pipes). Move-only.
class FileBytes {
 public:
  static absl::StatusOr<FileBytes> Open(const std::string& path);  // errors as ReadFileBytes
  FileBytes(FileBytes&& other) noexcept;
  FileBytes& operator=(FileBytes&& other) noexcept;
  FileBytes(const FileBytes&) = delete;
  FileBytes& operator=(const FileBytes&) = delete;
  ~FileBytes();
  absl::string_view view() const { return map_ ? absl::string_view(map_, size_) : absl::string_view(copy_); }

 private:
  FileBytes() = default;
  const char* map_ = nullptr;
  size_t size_ = 0;
  std::string copy_;
};
// Writes atomically enough for a CLI: to the path directly; INTERNAL / NOT_FOUND on failure.
absl::Status WriteFileBytes(const std::string& path, absl::string_view bytes);

// Whitespace-separated tokens over a text buffer. Errors say "<name>:<line>: <what>".
class TextCursor {
 public:
  TextCursor(absl::string_view text, absl::string_view name, size_t pos = 0) : text_(text), name_(name), pos_(pos) {}

  bool AtEnd();                   // true when only whitespace is left
  absl::string_view NextToken();  // empty at end of input
  absl::string_view PeekToken();
  absl::string_view RestOfLine();  // from the cursor to the end of the line, the newline consumed
  // Parsing the next token; `what` names the expected item in the message ("number of nodes").
  absl::Status NextInt(int64_t* out, absl::string_view what);
  absl::Status NextDouble(double* out, absl::string_view what);
  absl::Status Expect(absl::string_view token);  // the next token must equal `token`

  absl::Status Error(absl::string_view message) const;  // at the current position
  absl::Status ErrorAt(size_t pos, absl::string_view message) const;
  size_t pos() const { return pos_; }
  void set_pos(size_t pos) { pos_ = pos; }
  absl::string_view text() const { return text_; }
  absl::string_view name() const { return name_; }
  int LineAt(size_t pos) const;  // 1-based

 private:
  void SkipSpace();
  absl::string_view text_;
  absl::string_view name_;
  size_t pos_;
};

// Fixed-size reads from a binary buffer. Errors say "<name>: byte offset <n>: <what>".
class BinaryCursor {
 public:
  BinaryCursor(absl::string_view bytes, absl::string_view name, size_t pos = 0, bool swap = false)
      : bytes_(bytes), name_(name), pos_(pos), swap_(swap) {}

  template <typename T>
  absl::Status Read(T* out, absl::string_view what) {
    return ReadArray(out, 1, what);
  }
  // Reads n values of T (byte-swapped if the file's endianness differs).
  template <typename T>
  absl::Status ReadArray(T* out, size_t n, absl::string_view what) {
    if (n > (bytes_.size() - pos_) / sizeof(T)) {
      return Error(
          absl::StrCat("file ends inside ", what, ": need ", n * sizeof(T), " bytes, ", bytes_.size() - pos_, " left"));
    }
    std::memcpy(out, bytes_.data() + pos_, n * sizeof(T));
    if (swap_ && sizeof(T) > 1) {
      for (size_t i = 0; i < n; ++i) SwapBytes(&out[i]);
    }
    pos_ += n * sizeof(T);
    return absl::OkStatus();
  }
  absl::Status Skip(size_t n, absl::string_view what);
  absl::Status Error(absl::string_view message) const { return ErrorAt(pos_, message); }
  absl::Status ErrorAt(size_t pos, absl::string_view message) const;
  size_t pos() const { return pos_; }
  void set_pos(size_t pos) { pos_ = pos; }
  size_t remaining() const { return bytes_.size() - pos_; }

  template <typename T>
  static void SwapBytes(T* value) {
    unsigned char* b = reinterpret_cast<unsigned char*>(value);
    for (size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(b[i], b[sizeof(T) - 1 - i]);
  }

 private:
  absl::string_view bytes_;
  absl::string_view name_;
  size_t pos_;
  bool swap_;
};

// Maps a file's node tags (any int64, unique) to dense ids 0..n-1 in the order given. Contiguous tags are
// an offset, moderately sparse ones a dense table, others a sorted table with binary search.
class NodeTagMap {
 public:
  // INVALID_ARGUMENT if a tag repeats.
  static absl::StatusOr<NodeTagMap> Build(const std::vector<int64_t>& tags);
  core::Id Find(int64_t tag) const;  // kNone if absent

 private:
  int64_t first_ = 0;  // contiguous: id = tag - first_
  int64_t count_ = 0;
  bool contiguous_ = false;
  std::vector<core::Id> dense_;                       // dense_[tag - first_]
  std::vector<std::pair<int64_t, core::Id>> sorted_;  // (tag, id)
};

}  // namespace meshadapt::io

#endif  // MESHADAPT_CORE_IO_IO_UTIL_H_
