// SPDX-License-Identifier: Apache-2.0
#include "core/io/io_util.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cstdio>
#include <memory>
#include <utility>

#include "core/status_macros.h"

namespace meshadapt::io {
namespace {

// A pipe is read whole into memory: more than this is refused rather than exhausting it.
constexpr size_t kMaxStreamBytes = size_t{8} << 30;

bool IsSpace(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f' || c == '\v'; }

}  // namespace

absl::StatusOr<std::string> ReadFileBytes(const std::string& path) {
  std::unique_ptr<FILE, int (*)(FILE*)> f(std::fopen(path.c_str(), "rb"), &std::fclose);
  if (!f) return absl::NotFoundError(absl::StrCat(path, ": cannot open: ", std::strerror(errno)));
  // A directory opens fine and then reads as nothing (or fails with EISDIR); a device such as /dev/zero
  // never ends. Only regular files and pipes (a shell's <(...)) hold a mesh.
  struct stat st;
  if (::fstat(::fileno(f.get()), &st) == 0) {
    if (S_ISDIR(st.st_mode)) return absl::InvalidArgumentError(absl::StrCat(path, ": is a directory, not a file"));
    if (!S_ISREG(st.st_mode) && !S_ISFIFO(st.st_mode) && !S_ISSOCK(st.st_mode)) {
      return absl::InvalidArgumentError(absl::StrCat(path, ": not a regular file or a pipe"));
    }
  }
  std::string bytes;
  if (std::fseek(f.get(), 0, SEEK_END) == 0) {
    const long size = std::ftell(f.get());
    if (size > 0) {
      std::fseek(f.get(), 0, SEEK_SET);
      bytes.resize(static_cast<size_t>(size));
      if (std::fread(bytes.data(), 1, bytes.size(), f.get()) != bytes.size()) {
        return absl::InternalError(absl::StrCat(path, ": read error: ", std::strerror(errno)));
      }
      return bytes;
    }
    std::fseek(f.get(), 0, SEEK_SET);
  }
  // Not seekable (a pipe): read in chunks.
  char buf[1 << 16];
  size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, f.get())) > 0) {
    if (bytes.size() + n > kMaxStreamBytes) {
      return absl::InvalidArgumentError(
          absl::StrCat(path, ": more than ", kMaxStreamBytes >> 30, " GiB from a pipe; write it to a file first"));
    }
    bytes.append(buf, n);
  }
  if (std::ferror(f.get())) return absl::InternalError(absl::StrCat(path, ": read error"));
  return bytes;
}

absl::StatusOr<FileBytes> FileBytes::Open(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return absl::NotFoundError(absl::StrCat(path, ": cannot open: ", std::strerror(errno)));
  struct stat st;
  FileBytes bytes;
  if (::fstat(fd, &st) == 0 && S_ISREG(st.st_mode) && st.st_size > 0) {
    void* map = ::mmap(nullptr, static_cast<size_t>(st.st_size), PROT_READ, MAP_PRIVATE, fd, 0);
    if (map != MAP_FAILED) {
      ::madvise(map, static_cast<size_t>(st.st_size), MADV_SEQUENTIAL);
      bytes.map_ = static_cast<const char*>(map);
      bytes.size_ = static_cast<size_t>(st.st_size);
      ::close(fd);
      return bytes;
    }
  }
  ::close(fd);
  ASSIGN_OR_RETURN(bytes.copy_, ReadFileBytes(path));
  return bytes;
}

FileBytes::FileBytes(FileBytes&& other) noexcept
    : map_(std::exchange(other.map_, nullptr)), size_(std::exchange(other.size_, 0)), copy_(std::move(other.copy_)) {}

FileBytes& FileBytes::operator=(FileBytes&& other) noexcept {
  if (this != &other) {
    if (map_) ::munmap(const_cast<char*>(map_), size_);
    map_ = std::exchange(other.map_, nullptr);
    size_ = std::exchange(other.size_, 0);
    copy_ = std::move(other.copy_);
  }
  return *this;
}

FileBytes::~FileBytes() {
  if (map_) ::munmap(const_cast<char*>(map_), size_);
}

absl::Status WriteFileBytes(const std::string& path, absl::string_view bytes) {
  std::unique_ptr<FILE, int (*)(FILE*)> f(std::fopen(path.c_str(), "wb"), &std::fclose);
  if (!f) return absl::NotFoundError(absl::StrCat(path, ": cannot open for writing: ", std::strerror(errno)));
  if (std::fwrite(bytes.data(), 1, bytes.size(), f.get()) != bytes.size()) {
    return absl::InternalError(absl::StrCat(path, ": write error: ", std::strerror(errno)));
  }
  if (std::fclose(f.release()) != 0) {
    return absl::InternalError(absl::StrCat(path, ": write error on close: ", std::strerror(errno)));
  }
  return absl::OkStatus();
}

void TextCursor::SkipSpace() {
  while (pos_ < text_.size() && IsSpace(text_[pos_])) ++pos_;
}

bool TextCursor::AtEnd() {
  SkipSpace();
  return pos_ >= text_.size();
}

absl::string_view TextCursor::NextToken() {
  SkipSpace();
  const size_t start = pos_;
  while (pos_ < text_.size() && !IsSpace(text_[pos_])) ++pos_;
  return text_.substr(start, pos_ - start);
}

absl::string_view TextCursor::PeekToken() {
  const size_t saved = pos_;
  absl::string_view t = NextToken();
  pos_ = saved;
  return t;
}

absl::string_view TextCursor::RestOfLine() {
  const size_t start = pos_;
  size_t end = text_.find('\n', pos_);
  if (end == absl::string_view::npos) end = text_.size();
  pos_ = std::min(end + 1, text_.size());
  absl::string_view line = text_.substr(start, end - start);
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  return line;
}

absl::Status TextCursor::NextInt(int64_t* out, absl::string_view what) {
  SkipSpace();
  const size_t start = pos_;
  absl::string_view t = NextToken();
  if (t.empty()) return ErrorAt(start, absl::StrCat("file ends where ", what, " (an integer) was expected"));
  auto [ptr, ec] = std::from_chars(t.data(), t.data() + t.size(), *out);
  if (ec != std::errc() || ptr != t.data() + t.size()) {
    return ErrorAt(start, absl::StrCat("expected ", what, " (an integer), found '", t.substr(0, 40), "'"));
  }
  return absl::OkStatus();
}

absl::Status TextCursor::NextDouble(double* out, absl::string_view what) {
  SkipSpace();
  const size_t start = pos_;
  absl::string_view t = NextToken();
  if (t.empty()) return ErrorAt(start, absl::StrCat("file ends where ", what, " (a number) was expected"));
  const char* begin = t.data();
  if (*begin == '+') ++begin;  // from_chars rejects a leading '+', which some writers emit
  auto [ptr, ec] = std::from_chars(begin, t.data() + t.size(), *out);
  if (ec == std::errc::result_out_of_range) {
    return ErrorAt(start, absl::StrCat(what, " '", t.substr(0, 40), "' is out of range for a double"));
  }
  if (ec != std::errc() || ptr != t.data() + t.size()) {
    return ErrorAt(start, absl::StrCat("expected ", what, " (a number), found '", t.substr(0, 40), "'"));
  }
  return absl::OkStatus();
}

absl::Status TextCursor::Expect(absl::string_view token) {
  SkipSpace();
  const size_t start = pos_;
  absl::string_view t = NextToken();
  if (t != token) {
    return ErrorAt(start, absl::StrCat("expected '", token, "', found ",
                                       t.empty() ? "end of file" : absl::StrCat("'", t.substr(0, 40), "'")));
  }
  return absl::OkStatus();
}

int TextCursor::LineAt(size_t pos) const {
  pos = std::min(pos, text_.size());
  return 1 + static_cast<int>(std::count(text_.begin(), text_.begin() + static_cast<ptrdiff_t>(pos), '\n'));
}

absl::Status TextCursor::Error(absl::string_view message) const { return ErrorAt(pos_, message); }

absl::Status TextCursor::ErrorAt(size_t pos, absl::string_view message) const {
  return absl::InvalidArgumentError(absl::StrCat(name_, ":", LineAt(pos), ": ", message));
}

absl::Status BinaryCursor::Skip(size_t n, absl::string_view what) {
  if (n > bytes_.size() - pos_) {
    return Error(absl::StrCat("file ends inside ", what, ": need ", n, " bytes, ", bytes_.size() - pos_, " left"));
  }
  pos_ += n;
  return absl::OkStatus();
}

absl::Status BinaryCursor::ErrorAt(size_t pos, absl::string_view message) const {
  return absl::InvalidArgumentError(absl::StrCat(name_, ": byte offset ", pos, ": ", message));
}

absl::StatusOr<NodeTagMap> NodeTagMap::Build(const std::vector<int64_t>& tags) {
  NodeTagMap map;
  map.count_ = static_cast<int64_t>(tags.size());
  if (tags.empty()) {
    map.contiguous_ = true;
    return map;
  }
  map.first_ = tags[0];
  bool contiguous = true;
  int64_t lo = tags[0], hi = tags[0];
  for (size_t i = 0; i < tags.size(); ++i) {
    if (tags[i] != map.first_ + static_cast<int64_t>(i)) contiguous = false;
    lo = std::min(lo, tags[i]);
    hi = std::max(hi, tags[i]);
  }
  if (contiguous) {
    map.contiguous_ = true;
    return map;
  }
  map.first_ = lo;
  const uint64_t span = static_cast<uint64_t>(hi) - static_cast<uint64_t>(lo);
  if (span < 4 * tags.size() + 1024) {
    map.dense_.assign(span + 1, core::kNone);
    for (size_t i = 0; i < tags.size(); ++i) {
      core::Id& slot = map.dense_[tags[i] - lo];
      if (slot != core::kNone) {
        return absl::InvalidArgumentError(absl::StrCat("node tag ", tags[i], " is defined twice"));
      }
      slot = static_cast<core::Id>(i);
    }
    return map;
  }
  map.sorted_.reserve(tags.size());
  for (size_t i = 0; i < tags.size(); ++i) map.sorted_.emplace_back(tags[i], static_cast<core::Id>(i));
  std::sort(map.sorted_.begin(), map.sorted_.end());
  for (size_t i = 1; i < map.sorted_.size(); ++i) {
    if (map.sorted_[i].first == map.sorted_[i - 1].first) {
      return absl::InvalidArgumentError(absl::StrCat("node tag ", map.sorted_[i].first, " is defined twice"));
    }
  }
  return map;
}

core::Id NodeTagMap::Find(int64_t tag) const {
  if (contiguous_) {
    const int64_t i = tag - first_;
    return (i >= 0 && i < count_) ? static_cast<core::Id>(i) : core::kNone;
  }
  if (!dense_.empty()) {
    const int64_t i = tag - first_;
    return (i >= 0 && i < static_cast<int64_t>(dense_.size())) ? dense_[i] : core::kNone;
  }
  auto it = std::lower_bound(sorted_.begin(), sorted_.end(), std::pair<int64_t, core::Id>(tag, core::kNone));
  return (it != sorted_.end() && it->first == tag) ? it->second : core::kNone;
}

}  // namespace meshadapt::io
