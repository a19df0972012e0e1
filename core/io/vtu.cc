// SPDX-License-Identifier: Apache-2.0
// VTK XML unstructured grid (.vtu) reader and writer, with a small purpose-built XML scanner (no XML library)
// that stops at the raw appended data, a streaming base64 decoder and vtkZLibDataCompressor blocks.
#include "core/io/vtu.h"

#include <zlib.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <cstring>
#include <limits>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <type_traits>
#include <vector>

#include "absl/strings/ascii.h"
#include "absl/strings/escaping.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/strip.h"
#include "core/io/assemble.h"
#include "core/io/io_util.h"
#include "core/io/vtk_common.h"
#include "core/status_macros.h"

namespace meshadapt::io {
namespace {

using vtk::DType;

constexpr size_t kNpos = absl::string_view::npos;

bool IsXmlSpace(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; }

// ---------------------------------------------------------------------------------------------------------
// XML scanner: elements with attributes and one run of character data each. Comments, processing
// instructions and DOCTYPE are skipped. Scanning stops at <AppendedData>'s '_' marker: what follows may be raw
// bytes and is never looked at for markup.

struct XmlAttr {
  absl::string_view name;
  std::string value;  // entities decoded
};

struct XmlElement {
  absl::string_view name;
  std::vector<XmlAttr> attrs;
  size_t pos = 0;  // its '<'
  size_t text_begin = 0, text_end = 0;
  bool split_text = false;  // character data interrupted by markup
  int parent = -1;
  std::vector<int> children;

  const std::string* Attr(absl::string_view attr) const {
    for (const XmlAttr& a : attrs) {
      if (a.name == attr) return &a.value;
    }
    return nullptr;
  }
  // "<DataArray Name="offsets">" or "<Piece>", for messages.
  std::string Describe() const {
    const std::string* n = Attr("Name");
    return n ? absl::StrCat("<", name, " Name=\"", *n, "\">") : absl::StrCat("<", name, ">");
  }
};

struct XmlDoc {
  std::vector<XmlElement> elements;  // elements[0] is the root
  int appended = -1;                 // the <AppendedData> element
  size_t appended_begin = kNpos;     // first byte after its '_'
};

class XmlScanner {
 public:
  XmlScanner(absl::string_view bytes, absl::string_view name) : bytes_(bytes), lines_(bytes, name) {}

  absl::StatusOr<XmlDoc> Scan() {
    size_t pos = 0;
    if (absl::StartsWith(bytes_, "\xEF\xBB\xBF")) pos = 3;  // UTF-8 byte-order mark
    std::vector<int> open;
    bool root_closed = false;
    while (true) {
      const size_t lt = bytes_.find('<', pos);
      const size_t text_end = lt == kNpos ? bytes_.size() : lt;
      RETURN_IF_ERROR(Text(pos, text_end, open));
      if (lt == kNpos) break;
      pos = lt;
      const absl::string_view rest = bytes_.substr(pos);
      if (absl::StartsWith(rest, "<!--")) {
        ASSIGN_OR_RETURN(pos, SkipPast(pos, "-->", "comment"));
      } else if (absl::StartsWith(rest, "<![CDATA[")) {
        ASSIGN_OR_RETURN(const size_t end, SkipPast(pos, "]]>", "CDATA section"));
        RETURN_IF_ERROR(Text(pos + 9, end - 3, open));
        pos = end;
      } else if (absl::StartsWith(rest, "<?")) {
        ASSIGN_OR_RETURN(pos, SkipPast(pos, "?>", "processing instruction"));
      } else if (absl::StartsWith(rest, "<!")) {
        ASSIGN_OR_RETURN(pos, SkipPast(pos, ">", "declaration"));
      } else if (absl::StartsWith(rest, "</")) {
        size_t p = pos + 2;
        const absl::string_view name = Name(&p);
        while (p < bytes_.size() && IsXmlSpace(bytes_[p])) ++p;
        if (p >= bytes_.size() || bytes_[p] != '>') return Err(pos, absl::StrCat("malformed end tag </", name, ">"));
        if (open.empty()) return Err(pos, absl::StrCat("end tag </", name, "> without a start tag"));
        const XmlElement& top = doc_.elements[open.back()];
        if (top.name != name) {
          return Err(pos, absl::StrCat("end tag </", name, "> does not match <", top.name, "> opened on line ",
                                       lines_.LineAt(top.pos)));
        }
        open.pop_back();
        if (open.empty()) root_closed = true;
        pos = p + 1;
      } else {
        if (root_closed) return Err(pos, "markup after the end of the root element");
        bool self_closing = false;
        RETURN_IF_ERROR(StartTag(&pos, open, &self_closing));
        const int index = static_cast<int>(doc_.elements.size()) - 1;
        if (doc_.elements[index].name == "AppendedData" && !self_closing) return Appended(index, pos);
        if (!self_closing) open.push_back(index);
      }
    }
    if (doc_.elements.empty()) return Err(bytes_.size(), "no XML element in the file");
    if (!open.empty()) {
      const XmlElement& e = doc_.elements[open.back()];
      return Err(bytes_.size(),
                 absl::StrCat("file ends inside ", e.Describe(), " opened on line ", lines_.LineAt(e.pos)));
    }
    return std::move(doc_);
  }

  absl::Status Err(size_t pos, absl::string_view message) const { return lines_.ErrorAt(pos, message); }

 private:
  // Character data [b, e): kept for the innermost open element; outside the root only whitespace.
  absl::Status Text(size_t b, size_t e, const std::vector<int>& open) {
    size_t first = b;
    while (first < e && IsXmlSpace(bytes_[first])) ++first;
    if (first == e) return absl::OkStatus();
    if (open.empty()) return Err(first, "text outside the root element");
    XmlElement& el = doc_.elements[open.back()];
    if (el.text_end > el.text_begin) el.split_text = true;
    el.text_begin = b;
    el.text_end = e;
    return absl::OkStatus();
  }

  absl::StatusOr<size_t> SkipPast(size_t pos, absl::string_view terminator, absl::string_view what) const {
    const size_t end = bytes_.find(terminator, pos + 2);
    if (end == kNpos) return Err(pos, absl::StrCat("file ends inside an XML ", what));
    return end + terminator.size();
  }

  absl::string_view Name(size_t* p) const {
    const size_t b = *p;
    while (*p < bytes_.size() && !IsXmlSpace(bytes_[*p]) && bytes_[*p] != '/' && bytes_[*p] != '>' &&
           bytes_[*p] != '=' && bytes_[*p] != '<') {
      ++*p;
    }
    return bytes_.substr(b, *p - b);
  }

  static std::string DecodeEntities(absl::string_view v) {
    if (v.find('&') == kNpos) return std::string(v);
    std::string out;
    for (size_t i = 0; i < v.size(); ++i) {
      if (v[i] != '&') {
        out.push_back(v[i]);
        continue;
      }
      const size_t semi = v.find(';', i);
      const absl::string_view ent = semi == kNpos ? "" : v.substr(i + 1, semi - i - 1);
      char c = 0;
      if (ent == "lt") c = '<';
      if (ent == "gt") c = '>';
      if (ent == "amp") c = '&';
      if (ent == "quot") c = '"';
      if (ent == "apos") c = '\'';
      if (c == 0 && ent.size() > 1 && ent[0] == '#') {
        int base = 10;
        absl::string_view digits = ent.substr(1);
        if (digits[0] == 'x' || digits[0] == 'X') {
          base = 16;
          digits.remove_prefix(1);
        }
        unsigned code = 0;
        auto [ptr, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), code, base);
        if (ec == std::errc() && ptr == digits.data() + digits.size() && code > 0 && code < 128) {
          c = static_cast<char>(code);
        }
      }
      if (c == 0) {
        out.push_back('&');  // not an entity we know: keep it verbatim
        continue;
      }
      out.push_back(c);
      i = semi;
    }
    return out;
  }

  absl::Status StartTag(size_t* pos, const std::vector<int>& open, bool* self_closing) {
    const size_t lt = *pos;
    size_t p = lt + 1;
    XmlElement e;
    e.pos = lt;
    e.name = Name(&p);
    if (e.name.empty()) return Err(lt, "malformed XML tag");
    e.parent = open.empty() ? -1 : open.back();
    if (e.parent < 0 && !doc_.elements.empty()) return Err(lt, "a second root element");
    while (true) {
      while (p < bytes_.size() && IsXmlSpace(bytes_[p])) ++p;
      if (p >= bytes_.size()) return Err(lt, absl::StrCat("file ends inside the tag <", e.name, ">"));
      if (bytes_[p] == '>') {
        ++p;
        break;
      }
      if (bytes_[p] == '/') {
        if (p + 1 >= bytes_.size() || bytes_[p + 1] != '>') return Err(p, absl::StrCat("malformed tag <", e.name, ">"));
        *self_closing = true;
        p += 2;
        break;
      }
      const size_t attr_pos = p;
      const absl::string_view attr = Name(&p);
      while (p < bytes_.size() && IsXmlSpace(bytes_[p])) ++p;
      if (attr.empty() || p >= bytes_.size() || bytes_[p] != '=') {
        return Err(attr_pos, absl::StrCat("malformed attribute in <", e.name, ">"));
      }
      ++p;
      while (p < bytes_.size() && IsXmlSpace(bytes_[p])) ++p;
      if (p >= bytes_.size() || (bytes_[p] != '"' && bytes_[p] != '\'')) {
        return Err(attr_pos, absl::StrCat("<", e.name, " ", attr, ">: expected a quoted value"));
      }
      const size_t close = bytes_.find(bytes_[p], p + 1);
      if (close == kNpos) return Err(attr_pos, absl::StrCat("<", e.name, " ", attr, ">: unterminated value"));
      e.attrs.push_back({attr, DecodeEntities(bytes_.substr(p + 1, close - p - 1))});
      p = close + 1;
    }
    if (e.parent >= 0) doc_.elements[e.parent].children.push_back(static_cast<int>(doc_.elements.size()));
    doc_.elements.push_back(std::move(e));
    *pos = p;
    return absl::OkStatus();
  }

  // After <AppendedData ...>: whitespace, then '_', then the data. The file must end with the closing tags,
  // so a file cut inside the data is caught even though the data itself is never scanned.
  absl::StatusOr<XmlDoc> Appended(int index, size_t pos) {
    while (pos < bytes_.size() && IsXmlSpace(bytes_[pos])) ++pos;
    if (pos >= bytes_.size() || bytes_[pos] != '_') {
      return Err(pos, "<AppendedData>: expected '_' before the data");
    }
    doc_.appended = index;
    doc_.appended_begin = pos + 1;
    absl::string_view tail = absl::StripTrailingAsciiWhitespace(bytes_.substr(pos + 1));
    const bool closed = absl::ConsumeSuffix(&tail, "</VTKFile>") &&
                        absl::EndsWith(absl::StripTrailingAsciiWhitespace(tail), "</AppendedData>");
    if (!closed) {
      return absl::InvalidArgumentError(
          absl::StrCat(lines_.name(), ": byte offset ", bytes_.size(),
                       ": file ends inside <AppendedData> (expected </AppendedData></VTKFile> at the end)"));
    }
    return std::move(doc_);
  }

  absl::string_view bytes_;
  TextCursor lines_;  // for line numbers only
  XmlDoc doc_;
};

// ---------------------------------------------------------------------------------------------------------
// Byte sources for binary data: raw bytes in the file, or base64 text decoded on the fly.

class ByteSource {
 public:
  virtual ~ByteSource() = default;
  virtual absl::Status Read(char* dst, size_t n, absl::string_view what) = 0;
  // n bytes: a view into the file for raw data, else decoded into *storage.
  virtual absl::StatusOr<absl::string_view> View(size_t n, std::string* storage, absl::string_view what) = 0;
  virtual size_t MaxRemaining() const = 0;  // an upper bound on the bytes left
  virtual size_t pos() const = 0;           // file offset, for messages
  virtual bool raw() const = 0;
};

absl::Status ByteError(absl::string_view name, size_t pos, absl::string_view message) {
  return absl::InvalidArgumentError(absl::StrCat(name, ": byte offset ", pos, ": ", message));
}

class RawSource : public ByteSource {
 public:
  RawSource(absl::string_view bytes, absl::string_view name, size_t pos) : bytes_(bytes), name_(name), pos_(pos) {}
  absl::Status Read(char* dst, size_t n, absl::string_view what) override {
    ASSIGN_OR_RETURN(const absl::string_view v, View(n, nullptr, what));
    std::memcpy(dst, v.data(), n);
    return absl::OkStatus();
  }
  absl::StatusOr<absl::string_view> View(size_t n, std::string*, absl::string_view what) override {
    if (n > bytes_.size() - pos_) {
      return ByteError(
          name_, pos_,
          absl::StrCat("file ends inside ", what, ": need ", n, " bytes, ", bytes_.size() - pos_, " left"));
    }
    const absl::string_view v = bytes_.substr(pos_, n);
    pos_ += n;
    return v;
  }
  size_t MaxRemaining() const override { return bytes_.size() - pos_; }
  size_t pos() const override { return pos_; }
  bool raw() const override { return true; }

 private:
  absl::string_view bytes_;
  absl::string_view name_;
  size_t pos_;
};

// Base64 with whitespace allowed anywhere and padding allowed at the end of any 4-character group: VTK and
// meshio encode a header and its data as separate base64 chunks, others as one.
class Base64Source : public ByteSource {
 public:
  Base64Source(absl::string_view bytes, absl::string_view name, size_t begin, size_t end)
      : bytes_(bytes), name_(name), pos_(begin), end_(end) {}

  absl::Status Read(char* dst, size_t n, absl::string_view what) override {
    const unsigned char* t = reinterpret_cast<const unsigned char*>(bytes_.data());
    const std::array<int8_t, 256>& dec = Table();
    size_t got = 0;
    while (got < n) {
      while (got < n && npending_ > 0) {
        dst[got++] = pending_[3 - npending_];
        --npending_;
      }
      // Fast path: four plain symbols give three bytes.
      while (n - got >= 3 && end_ - pos_ >= 4) {
        const int a = dec[t[pos_]], b = dec[t[pos_ + 1]], c = dec[t[pos_ + 2]], d = dec[t[pos_ + 3]];
        if ((a | b | c | d) < 0) break;
        const uint32_t v = (uint32_t(a) << 18) | (uint32_t(b) << 12) | (uint32_t(c) << 6) | uint32_t(d);
        dst[got] = static_cast<char>(v >> 16);
        dst[got + 1] = static_cast<char>(v >> 8);
        dst[got + 2] = static_cast<char>(v);
        got += 3;
        pos_ += 4;
      }
      if (got < n) RETURN_IF_ERROR(DecodeGroup(got, n, what));
    }
    return absl::OkStatus();
  }

  absl::StatusOr<absl::string_view> View(size_t n, std::string* storage, absl::string_view what) override {
    if (n > MaxRemaining()) {
      return ByteError(
          name_, pos_,
          absl::StrCat("base64 data ends inside ", what, ": need ", n, " bytes, at most ", MaxRemaining(), " left"));
    }
    storage->resize(n);
    RETURN_IF_ERROR(Read(storage->data(), n, what));
    return absl::string_view(*storage);
  }

  size_t MaxRemaining() const override { return (end_ - pos_) / 4 * 3 + 3 + npending_; }
  size_t pos() const override { return pos_; }
  bool raw() const override { return false; }

 private:
  static constexpr int8_t kSpace = -2, kPad = -3, kBad = -1;
  static const std::array<int8_t, 256>& Table() {
    static const std::array<int8_t, 256> table = [] {
      std::array<int8_t, 256> t;
      t.fill(kBad);
      const char* alphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
      for (int i = 0; i < 64; ++i) t[static_cast<unsigned char>(alphabet[i])] = static_cast<int8_t>(i);
      for (char c : {' ', '\t', '\n', '\r'}) t[static_cast<unsigned char>(c)] = kSpace;
      t['='] = kPad;
      return t;
    }();
    return table;
  }

  // One group of four symbols (skipping whitespace) into pending_.
  absl::Status DecodeGroup(size_t got, size_t n, absl::string_view what) {
    const std::array<int8_t, 256>& dec = Table();
    int sym[4];
    int pads = 0;
    for (int k = 0; k < 4; ++k) {
      while (pos_ < end_ && dec[static_cast<unsigned char>(bytes_[pos_])] == kSpace) ++pos_;
      if (pos_ >= end_) {
        return ByteError(name_, pos_,
                         absl::StrCat("base64 data ends inside ", what, " after ", got, " of ", n, " bytes"));
      }
      const unsigned char c = static_cast<unsigned char>(bytes_[pos_]);
      const int v = dec[c];
      if (v == kBad || (v == kPad && k < 2) || (v != kPad && pads > 0)) {
        return ByteError(name_, pos_,
                         absl::StrCat(what, ": invalid base64 ",
                                      v == kBad ? absl::StrCat("character 0x", absl::Hex(c, absl::kZeroPad2))
                                                : std::string("padding")));
      }
      if (v == kPad) ++pads;
      sym[k] = v == kPad ? 0 : v;
      ++pos_;
    }
    const uint32_t v = (uint32_t(sym[0]) << 18) | (uint32_t(sym[1]) << 12) | (uint32_t(sym[2]) << 6) | uint32_t(sym[3]);
    const int nbytes = 3 - pads;
    // pending_ is consumed from index 3 - npending_.
    for (int i = 0; i < nbytes; ++i) pending_[3 - nbytes + i] = static_cast<char>(v >> (16 - 8 * i));
    npending_ = nbytes;
    return absl::OkStatus();
  }

  absl::string_view bytes_;
  absl::string_view name_;
  size_t pos_, end_;
  char pending_[3] = {0, 0, 0};
  int npending_ = 0;
};

// ---------------------------------------------------------------------------------------------------------
// The VTU reader.

enum class Format { kAscii, kBinary, kAppended };

struct ArrayInfo {
  const XmlElement* e = nullptr;
  std::string what;  // e->Describe()
  DType type = DType::kFloat64;
  Format format = Format::kAscii;
  int64_t ncomp = 1;
  size_t raw_data_pos = kNpos;  // file offset of value 0 when the data is raw and uncompressed
};

class VtuReader {
 public:
  VtuReader(absl::string_view bytes, absl::string_view name, const ReadOptions& options)
      : bytes_(bytes), name_(name), options_(options), lines_(bytes, name) {}

  absl::StatusOr<MeshFile> Parse() {
    XmlScanner scanner(bytes_, name_);
    ASSIGN_OR_RETURN(doc_, scanner.Scan());
    const XmlElement& root = doc_.elements[0];
    if (root.name != "VTKFile") {
      return Err(root.pos, absl::StrCat("expected the root element <VTKFile>, found <", root.name, ">"));
    }
    RETURN_IF_ERROR(ParseRoot(root));
    const XmlElement* grid = Child(root, "UnstructuredGrid");
    if (!grid) return Err(root.pos, "<VTKFile type=\"UnstructuredGrid\"> has no <UnstructuredGrid> element");
    if (doc_.appended >= 0) RETURN_IF_ERROR(ParseAppended(doc_.elements[doc_.appended]));

    std::vector<double> coords;
    FileCells cells;
    FileData data;
    int npieces = 0;
    for (int c : grid->children) {
      const XmlElement& piece = doc_.elements[c];
      if (piece.name != "Piece") continue;
      ++npieces;
      RETURN_IF_ERROR(ParsePiece(piece, &coords, &cells, &data));
    }
    if (npieces == 0) return Err(grid->pos, "<UnstructuredGrid> has no <Piece>");
    return AssembleMeshFile(name_, std::move(coords), std::move(cells), std::move(data));
  }

 private:
  absl::Status Err(size_t pos, absl::string_view message) const { return lines_.ErrorAt(pos, message); }

  const XmlElement* Child(const XmlElement& e, absl::string_view name) const {
    for (int c : e.children) {
      if (doc_.elements[c].name == name) return &doc_.elements[c];
    }
    return nullptr;
  }

  absl::Status ParseRoot(const XmlElement& root) {
    const std::string* type = root.Attr("type");
    if (!type || *type != "UnstructuredGrid") {
      return Err(root.pos, absl::StrCat("<VTKFile type=\"", type ? *type : "",
                                        "\">: meshadapt reads only type=\"UnstructuredGrid\""));
    }
    const std::string* order = root.Attr("byte_order");
    if (order && *order != "LittleEndian" && *order != "BigEndian") {
      return Err(root.pos, absl::StrCat("<VTKFile byte_order=\"", *order, "\">: expected LittleEndian or BigEndian"));
    }
    const bool little = !order || *order == "LittleEndian";
    swap_ = little != vtk::kHostLittleEndian;
    const std::string* header = root.Attr("header_type");
    if (header && *header != "UInt32" && *header != "UInt64") {
      return Err(root.pos, absl::StrCat("<VTKFile header_type=\"", *header, "\">: expected UInt32 or UInt64"));
    }
    header_size_ = header && *header == "UInt64" ? 8 : 4;
    const std::string* compressor = root.Attr("compressor");
    if (compressor && !compressor->empty()) {
      compressor_ = *compressor;
      compressed_ = true;
    }
    return absl::OkStatus();
  }

  absl::Status ParseAppended(const XmlElement& e) {
    const std::string* enc = e.Attr("encoding");
    if (!enc || (*enc != "raw" && *enc != "base64")) {
      return Err(e.pos, absl::StrCat("<AppendedData encoding=\"", enc ? *enc : "", "\">: expected raw or base64"));
    }
    appended_raw_ = *enc == "raw";
    return absl::OkStatus();
  }

  absl::StatusOr<int64_t> IntAttr(const XmlElement& e, absl::string_view attr, int64_t max) const {
    const std::string* v = e.Attr(attr);
    if (!v) return Err(e.pos, absl::StrCat(e.Describe(), ": missing attribute ", attr));
    int64_t out;
    auto [ptr, ec] = std::from_chars(v->data(), v->data() + v->size(), out);
    if (ec != std::errc() || ptr != v->data() + v->size() || out < 0 || out > max) {
      return Err(e.pos, absl::StrCat("<", e.name, " ", attr, "=\"", v->substr(0, 40),
                                     "\">: expected an integer from 0 to ", max));
    }
    return out;
  }

  absl::StatusOr<ArrayInfo> Info(const XmlElement& e) const {
    ArrayInfo info;
    info.e = &e;
    info.what = e.Describe();
    const std::string* type = e.Attr("type");
    if (!type) return Err(e.pos, absl::StrCat(info.what, ": missing attribute type"));
    const std::optional<DType> t = vtk::DTypeFromVtuName(*type);
    if (!t) return Err(e.pos, absl::StrCat(info.what, ": unsupported type=\"", type->substr(0, 40), "\""));
    info.type = *t;
    const std::string* format = e.Attr("format");
    if (!format || *format == "ascii") {
      info.format = Format::kAscii;
    } else if (*format == "binary") {
      info.format = Format::kBinary;
    } else if (*format == "appended") {
      info.format = Format::kAppended;
    } else {
      return Err(e.pos, absl::StrCat(info.what, ": unknown format=\"", format->substr(0, 40),
                                     "\" (expected ascii, binary or appended)"));
    }
    if (e.Attr("NumberOfComponents")) {
      ASSIGN_OR_RETURN(info.ncomp, IntAttr(e, "NumberOfComponents", 1 << 20));
    }
    if (info.format != Format::kAppended && e.split_text) {
      return Err(e.pos, absl::StrCat(info.what, ": the data is interrupted by markup"));
    }
    return info;
  }

  absl::StatusOr<uint64_t> HeaderInt(ByteSource* src, absl::string_view what) const {
    char buf[8];
    RETURN_IF_ERROR(src->Read(buf, header_size_, what));
    if (header_size_ == 4) {
      uint32_t v;
      std::memcpy(&v, buf, 4);
      return swap_ ? vtk::ByteSwap(v) : v;
    }
    uint64_t v;
    std::memcpy(&v, buf, 8);
    return swap_ ? vtk::ByteSwap(v) : v;
  }

  // The binary data of an array: header, then the bytes (zlib blocks when compressed). `expected` is the byte
  // count the array must have; `why` says where that count comes from.
  absl::StatusOr<absl::string_view> Payload(ArrayInfo* info, size_t n, absl::string_view why, std::string* storage) {
    const XmlElement& e = *info->e;
    const absl::string_view what = info->what;
    if (compressed_ && compressor_ != "vtkZLibDataCompressor") {
      return Err(e.pos, absl::StrCat(what, ": compressor=\"", compressor_, "\" is not supported (meshadapt reads ",
                                     "uncompressed data and vtkZLibDataCompressor only)"));
    }
    std::unique_ptr<ByteSource> src;
    if (info->format == Format::kBinary) {
      // No character data: point messages at the element.
      const bool empty = e.text_end <= e.text_begin;
      src = std::make_unique<Base64Source>(bytes_, name_, empty ? e.pos : e.text_begin, empty ? e.pos : e.text_end);
    } else {
      if (doc_.appended < 0) return Err(e.pos, absl::StrCat(what, ": format=\"appended\" but no <AppendedData>"));
      const std::string* off = e.Attr("offset");
      uint64_t offset = 0;
      auto [ptr, ec] = off ? std::from_chars(off->data(), off->data() + off->size(), offset)
                           : std::from_chars_result{nullptr, std::errc::invalid_argument};
      if (!off || ec != std::errc() || ptr != off->data() + off->size()) {
        return Err(e.pos, absl::StrCat(what, ": format=\"appended\" needs an integer offset attribute"));
      }
      const size_t avail = bytes_.size() - doc_.appended_begin;
      if (offset > avail) {
        return Err(e.pos, absl::StrCat(what, ": offset=\"", offset, "\" is past the end of the appended data (", avail,
                                       " bytes)"));
      }
      const size_t at = doc_.appended_begin + static_cast<size_t>(offset);
      if (appended_raw_) {
        src = std::make_unique<RawSource>(bytes_, name_, at);
      } else {
        src = std::make_unique<Base64Source>(bytes_, name_, at, bytes_.size());
      }
    }
    const size_t size = vtk::DTypeSize(info->type);
    if (n > std::numeric_limits<size_t>::max() / size) return Err(e.pos, absl::StrCat(what, ": too many values"));
    const uint64_t expected = static_cast<uint64_t>(n) * size;
    const size_t header_pos = src->pos();
    auto mismatch = [&](uint64_t got) {
      return ByteError(name_, header_pos,
                       absl::StrCat(what, ": the data header says ", got, " bytes, but ", n, " values of ",
                                    vtk::DTypeName(info->type), " (", why, ") need ", expected));
    };
    if (!compressed_) {
      ASSIGN_OR_RETURN(const uint64_t nbytes, HeaderInt(src.get(), what));
      if (nbytes != expected) return mismatch(nbytes);
      if (src->raw()) info->raw_data_pos = src->pos();
      return src->View(static_cast<size_t>(nbytes), storage, what);
    }
    ASSIGN_OR_RETURN(const uint64_t nblocks, HeaderInt(src.get(), what));
    ASSIGN_OR_RETURN(const uint64_t block_size, HeaderInt(src.get(), what));
    ASSIGN_OR_RETURN(const uint64_t last_size, HeaderInt(src.get(), what));
    if (nblocks > src->MaxRemaining() / header_size_) {
      return ByteError(name_, header_pos,
                       absl::StrCat(what, ": ", nblocks, " compressed blocks cannot fit in the ", src->MaxRemaining(),
                                    " bytes left"));
    }
    std::vector<uint64_t> csizes(nblocks);
    for (uint64_t& c : csizes) {
      ASSIGN_OR_RETURN(c, HeaderInt(src.get(), what));
    }
    uint64_t total = 0;
    if (nblocks > 0) {
      if (last_size > block_size ||
          (nblocks - 1 > 0 && block_size > std::numeric_limits<uint64_t>::max() / (nblocks - 1))) {
        return ByteError(name_, header_pos,
                         absl::StrCat(what, ": invalid compression header (", nblocks, " blocks of ", block_size,
                                      " bytes, last ", last_size, ")"));
      }
      total = (nblocks - 1) * block_size + (last_size ? last_size : block_size);
    }
    if (total != expected) return mismatch(total);
    uint64_t csum = 0;
    for (size_t b = 0; b < nblocks; ++b) {
      const uint64_t usize = b + 1 == nblocks && last_size ? last_size : block_size;
      // Deflate cannot expand data more than about 1032:1; a header claiming more lies (and must not make us
      // allocate).
      if (csizes[b] > src->MaxRemaining() || usize / 1032 > csizes[b] + 64) {
        return ByteError(name_, header_pos,
                         absl::StrCat(what, ": compressed block ", b, " of ", csizes[b], " bytes is invalid for ",
                                      usize, " bytes of data"));
      }
      csum += csizes[b];
    }
    const size_t data_pos = src->pos();
    std::string cstorage;
    ASSIGN_OR_RETURN(const absl::string_view cdata, src->View(static_cast<size_t>(csum), &cstorage, what));
    storage->resize(static_cast<size_t>(total));
    uint64_t cat = 0, uat = 0;
    for (size_t b = 0; b < nblocks; ++b) {
      const uint64_t usize = b + 1 == nblocks && last_size ? last_size : block_size;
      uLongf len = static_cast<uLongf>(usize);
      const int rc = uncompress(reinterpret_cast<Bytef*>(storage->data() + uat), &len,
                                reinterpret_cast<const Bytef*>(cdata.data() + cat), static_cast<uLong>(csizes[b]));
      if (rc != Z_OK || len != usize) {
        return ByteError(name_, src->raw() ? data_pos + cat : data_pos,
                         absl::StrCat(what, ": zlib data of compressed block ", b, " is corrupt (",
                                      rc == Z_OK ? "wrong size" : zError(rc), ")"));
      }
      cat += csizes[b];
      uat += usize;
    }
    return absl::string_view(*storage);
  }

  TextCursor AsciiCursor(const XmlElement& e) const {
    return TextCursor(bytes_.substr(0, e.text_end), name_, e.text_begin);
  }

  absl::Status CheckAsciiEnd(const ArrayInfo& info, TextCursor* cur, size_t n) const {
    if (!cur->AtEnd()) return cur->Error(absl::StrCat(info.what, ": more than the expected ", n, " values"));
    return absl::OkStatus();
  }

  absl::Status AsciiGuard(const ArrayInfo& info, size_t n) const {
    if (n > vtk::MaxTokens(info.e->text_end - info.e->text_begin)) {
      return Err(info.e->pos, absl::StrCat(info.what, ": expected ", n, " values, the data is too short"));
    }
    return absl::OkStatus();
  }

  // Where value i of an array is, for messages.
  absl::Status ValueError(const ArrayInfo& info, size_t i, absl::string_view message) const {
    if (info.format == Format::kAscii) {
      TextCursor c = AsciiCursor(*info.e);
      for (size_t k = 0; k < i && !c.AtEnd(); ++k) c.NextToken();
      c.AtEnd();
      return c.Error(absl::StrCat(info.what, ": ", message));
    }
    if (info.raw_data_pos != kNpos) {
      return ByteError(name_, info.raw_data_pos + i * vtk::DTypeSize(info.type),
                       absl::StrCat(info.what, ": ", message));
    }
    return Err(info.e->pos, absl::StrCat(info.what, ": ", message));
  }

  absl::Status RequireIntegral(const ArrayInfo& info) const {
    if (vtk::DTypeIsIntegral(info.type)) return absl::OkStatus();
    return Err(info.e->pos,
               absl::StrCat(info.what, ": type=\"", vtk::DTypeName(info.type), "\", expected an integer type"));
  }

  // Reads n values into (*out)[at, at + n), growing *out only once the data is known to be there.
  template <typename T>
  absl::Status ReadArray(ArrayInfo* info, size_t n, absl::string_view why, std::vector<T>* out, size_t at = 0) {
    if constexpr (std::is_integral_v<T>) RETURN_IF_ERROR(RequireIntegral(*info));
    if (info->format == Format::kAscii) {
      RETURN_IF_ERROR(AsciiGuard(*info, n));
      out->resize(at + n);
      TextCursor cur = AsciiCursor(*info->e);
      if constexpr (std::is_integral_v<T>) {
        RETURN_IF_ERROR(vtk::ParseAsciiInts(&cur, n, out->data() + at, info->what));
      } else {
        RETURN_IF_ERROR(vtk::ParseAsciiDoubles(&cur, n, out->data() + at, info->what));
      }
      return CheckAsciiEnd(*info, &cur, n);
    }
    std::string storage;
    ASSIGN_OR_RETURN(const absl::string_view data, Payload(info, n, why, &storage));
    out->resize(at + n);
    vtk::ConvertValues(data.data(), info->type, swap_, n, out->data() + at);
    return absl::OkStatus();
  }

  // Connectivity: ids in [0, npoints), shifted by base.
  absl::Status ReadIds(ArrayInfo* info, size_t n, int64_t npoints, core::Id base,
                       const std::vector<int64_t>& begin_offsets, std::vector<core::Id>* out) {
    RETURN_IF_ERROR(RequireIntegral(*info));
    size_t bad = n;
    int64_t bad_value = 0;
    if (info->format == Format::kAscii) {
      std::vector<int64_t> values;
      RETURN_IF_ERROR(ReadArray(info, n, "", &values));
      out->resize(n);
      bad = vtk::ConvertIds(values.data(), n, npoints, base, out->data());
      if (bad != n) bad_value = values[bad];
    } else {
      std::string storage;
      ASSIGN_OR_RETURN(const absl::string_view data, Payload(info, n, "the last offset", &storage));
      out->resize(n);
      bad = vtk::ConvertIds(data.data(), info->type, swap_, n, npoints, base, out->data());
      if (bad != n) {
        vtk::ConvertValues(data.data() + bad * vtk::DTypeSize(info->type), info->type, swap_, 1, &bad_value);
      }
    }
    if (bad != n) {
      const int64_t cell = std::upper_bound(begin_offsets.begin(), begin_offsets.end(), static_cast<int64_t>(bad)) -
                           begin_offsets.begin() - 1;
      return ValueError(*info, bad,
                        absl::StrCat("cell ", cell, " of the piece references point ", bad_value,
                                     ", but the piece has ", npoints, " points"));
    }
    return absl::OkStatus();
  }

  // The kept (ReadOptions::ForArray) arrays of <PointData> / <CellData>, appended at tuple `base` (an array
  // some earlier piece lacked, or had with other components, is left short, so AssembleMeshFile drops it).
  absl::Status ReadKeptArrays(const XmlElement* section, size_t n, absl::string_view why, size_t base,
                              std::map<std::string, std::vector<double>>* out, std::map<std::string, int>* components,
                              std::set<std::string>* names) {
    if (!section) return absl::OkStatus();
    for (int c : section->children) {
      const XmlElement& e = doc_.elements[c];
      const std::string* name = e.Attr("Name");
      if (e.name == "DataArray" && name) names->insert(*name);
      if (e.name != "DataArray" || !name || !options_.Keeps(*name)) continue;
      ASSIGN_OR_RETURN(ArrayInfo info, Info(e));
      switch (options_.ForArray(*name, info.ncomp)) {
        case ReadOptions::Action::kRead:
          break;
        case ReadOptions::Action::kSkip:
          continue;
        case ReadOptions::Action::kRefuse:
          return Err(e.pos, absl::StrCat(info.what, ": NumberOfComponents=\"", info.ncomp, "\", expected 1",
                                         options_.vector_arrays ? absl::StrCat(" to ", kMaxComponents) : ""));
      }
      const size_t nc = static_cast<size_t>(info.ncomp);
      std::vector<double>& values = (*out)[*name];
      const int known = components->try_emplace(*name, info.ncomp).first->second;
      if (values.size() != base * nc || known != info.ncomp) continue;
      RETURN_IF_ERROR(ReadArray(&info, n * nc, why, &values, base * nc));
    }
    return absl::OkStatus();
  }

  absl::Status ParsePiece(const XmlElement& piece, std::vector<double>* coords, FileCells* cells, FileData* data) {
    ASSIGN_OR_RETURN(const int64_t npoints, IntAttr(piece, "NumberOfPoints", core::kMaxId));
    ASSIGN_OR_RETURN(const int64_t ncells, IntAttr(piece, "NumberOfCells", core::kMaxId));
    const int64_t point_base = static_cast<int64_t>(coords->size() / 3);
    const int64_t cell_base = static_cast<int64_t>(cells->kinds.size());
    if (point_base + npoints > core::kMaxId || cell_base + ncells > core::kMaxId) {
      return Err(piece.pos, "the pieces together are beyond 32-bit ids");
    }

    // Points.
    const XmlElement* points = Child(piece, "Points");
    const XmlElement* parray = points ? Child(*points, "DataArray") : nullptr;
    if (!parray) return Err(piece.pos, "<Piece> has no <Points><DataArray>");
    ASSIGN_OR_RETURN(ArrayInfo pinfo, Info(*parray));
    if (pinfo.ncomp != 3) {
      return Err(parray->pos, absl::StrCat(pinfo.what, ": NumberOfComponents=\"", pinfo.ncomp, "\", expected 3"));
    }
    RETURN_IF_ERROR(ReadArray(&pinfo, static_cast<size_t>(npoints) * 3, "NumberOfPoints x 3 components", coords,
                              static_cast<size_t>(point_base) * 3));
    RETURN_IF_ERROR(ReadKeptArrays(Child(piece, "PointData"), static_cast<size_t>(npoints), "NumberOfPoints",
                                   static_cast<size_t>(point_base), &data->point, &data->point_components,
                                   &data->point_names));
    RETURN_IF_ERROR(ReadKeptArrays(Child(piece, "CellData"), static_cast<size_t>(ncells), "NumberOfCells",
                                   static_cast<size_t>(cell_base), &data->cell, &data->cell_components,
                                   &data->cell_names));

    // Cells.
    const XmlElement* cells_el = Child(piece, "Cells");
    if (!cells_el) return Err(piece.pos, "<Piece> has no <Cells>");
    const XmlElement *conn_el = nullptr, *off_el = nullptr, *types_el = nullptr;
    for (int c : cells_el->children) {
      const XmlElement& e = doc_.elements[c];
      const std::string* n = e.Attr("Name");
      if (e.name != "DataArray" || !n) continue;
      if (*n == "connectivity") conn_el = &e;
      if (*n == "offsets") off_el = &e;
      if (*n == "types") types_el = &e;
    }
    const std::pair<const XmlElement*, absl::string_view> required[] = {
        {off_el, "offsets"}, {conn_el, "connectivity"}, {types_el, "types"}};
    for (const auto& [el, n] : required) {
      if (!el) return Err(cells_el->pos, absl::StrCat("<Cells> has no <DataArray Name=\"", n, "\">"));
    }
    ASSIGN_OR_RETURN(ArrayInfo oinfo, Info(*off_el));
    std::vector<int64_t> offsets = {0};  // VTU lists end offsets; we keep begin offsets, ncells + 1
    RETURN_IF_ERROR(ReadArray(&oinfo, static_cast<size_t>(ncells), "NumberOfCells", &offsets, 1));
    for (size_t i = 1; i < offsets.size(); ++i) {
      if (offsets[i] < offsets[i - 1]) {
        return ValueError(
            oinfo, i - 1,
            absl::StrCat("offset ", i - 1, " (", offsets[i], ") is ",
                         i == 1 ? "negative" : absl::StrCat("less than the one before (", offsets[i - 1], ")")));
      }
    }
    ASSIGN_OR_RETURN(ArrayInfo cinfo, Info(*conn_el));
    if (offsets.back() > core::kMaxId) {
      return ValueError(oinfo, offsets.size() - 2,
                        absl::StrCat("the last offset (", offsets.back(), ") is beyond 32-bit ids"));
    }
    std::vector<core::Id> conn;
    RETURN_IF_ERROR(ReadIds(&cinfo, static_cast<size_t>(offsets.back()), npoints, static_cast<core::Id>(point_base),
                            offsets, &conn));
    ASSIGN_OR_RETURN(ArrayInfo tinfo, Info(*types_el));
    std::vector<int64_t> types;
    RETURN_IF_ERROR(ReadArray(&tinfo, static_cast<size_t>(ncells), "NumberOfCells", &types));

    // Block ids.
    std::vector<int32_t> tags(static_cast<size_t>(ncells), 0);
    const XmlElement* best = nullptr;
    int best_priority = std::numeric_limits<int>::max();
    if (const XmlElement* cell_data = Child(piece, "CellData")) {
      for (int c : cell_data->children) {
        const XmlElement& e = doc_.elements[c];
        const std::string* n = e.Attr("Name");
        if (e.name != "DataArray" || !n) continue;
        const int p = vtk::BlockIdPriority(*n);
        if (p >= 0 && p < best_priority) {
          best = &e;
          best_priority = p;
        }
      }
    }
    if (best) {
      ASSIGN_OR_RETURN(ArrayInfo binfo, Info(*best));
      if (binfo.ncomp != 1) {
        return Err(best->pos, absl::StrCat(binfo.what, ": block ids must have 1 component, not ", binfo.ncomp));
      }
      std::vector<double> values;
      RETURN_IF_ERROR(ReadArray(&binfo, static_cast<size_t>(ncells), "NumberOfCells", &values));
      const size_t bad = vtk::ToBlockIds(values, &tags);
      if (bad != values.size()) {
        return ValueError(binfo, bad,
                          absl::StrCat("value ", values[bad], " of cell ", bad, " is not an integral block id"));
      }
    }

    return vtk::AppendFileCells(types, offsets, std::move(conn), std::move(tags), cell_base, cells,
                                [&](int64_t cell, vtk::CellProblem problem, absl::string_view message) {
                                  return problem == vtk::CellProblem::kType
                                             ? ValueError(tinfo, static_cast<size_t>(cell), message)
                                             : ValueError(oinfo, static_cast<size_t>(cell), message);
                                });
  }

  absl::string_view bytes_;
  absl::string_view name_;
  const ReadOptions& options_;
  TextCursor lines_;
  XmlDoc doc_;
  bool swap_ = false;
  size_t header_size_ = 4;
  bool compressed_ = false;
  std::string compressor_;
  bool appended_raw_ = true;
};

// ---------------------------------------------------------------------------------------------------------
// The writer.

// VTK's default block size; meshio uses the same.
constexpr size_t kBlockSize = 32768;

// One array's binary block: UInt64 header(s) then the data, zlib-compressed per 32 KiB block if asked.
struct Block {
  std::string header;
  std::string data;
};

absl::StatusOr<Block> MakeBlock(absl::string_view bytes, bool compress) {
  Block b;
  if (!compress) {
    const uint64_t n = bytes.size();
    vtk::AppendRaw(&b.header, &n, 1, false);
    b.data = std::string(bytes);
    return b;
  }
  const uint64_t nblocks = (bytes.size() + kBlockSize - 1) / kBlockSize;
  const uint64_t last = bytes.size() % kBlockSize;  // 0: the last block is full (VTK's convention)
  std::vector<uint64_t> header = {nblocks, kBlockSize, last};
  std::vector<Bytef> buf(compressBound(kBlockSize));
  for (uint64_t i = 0; i < nblocks; ++i) {
    const absl::string_view chunk = bytes.substr(i * kBlockSize, kBlockSize);
    uLongf len = static_cast<uLongf>(buf.size());
    if (compress2(buf.data(), &len, reinterpret_cast<const Bytef*>(chunk.data()), static_cast<uLong>(chunk.size()),
                  Z_DEFAULT_COMPRESSION) != Z_OK) {
      return absl::InternalError("zlib compression failed");
    }
    header.push_back(len);
    b.data.append(reinterpret_cast<const char*>(buf.data()), len);
  }
  vtk::AppendRaw(&b.header, header.data(), header.size(), false);
  return b;
}

template <typename T>
std::string LittleEndianBytes(const std::vector<T>& v) {
  std::string s;
  vtk::AppendRaw(&s, v.data(), v.size(), false);
  return s;
}

}  // namespace

absl::StatusOr<MeshFile> ParseVtu(absl::string_view bytes, absl::string_view name, const ReadOptions& options) {
  VtuReader reader(bytes, name, options);
  return reader.Parse();
}

absl::StatusOr<std::string> FormatVtu(const MeshFile& file, const WriteOptions& options) {
  RETURN_IF_ERROR(vtk::CheckWritable(file));
  const core::Mesh& m = file.mesh;
  const int64_t npoints = m.nverts();
  const int64_t ncells = vtk::TotalCells(file);
  const bool ascii = options.encoding == Encoding::kAscii;
  // Compression applies to binary arrays only; ASCII files ignore it.
  const bool compress = options.vtu_compress && !ascii;
  const char* format = ascii ? "ascii" : options.encoding == Encoding::kBase64 ? "binary" : "appended";

  std::vector<int64_t> conn, offsets;
  std::vector<uint8_t> types;
  std::vector<int32_t> tags;
  conn.reserve(vtk::TotalConnectivity(file));
  offsets.reserve(ncells);
  types.reserve(ncells);
  tags.reserve(ncells);
  vtk::ForEachCell(file, [&](uint8_t type, const core::Id* v, int n, int32_t tag) {
    conn.insert(conn.end(), v, v + n);
    offsets.push_back(static_cast<int64_t>(conn.size()));
    types.push_back(type);
    tags.push_back(tag);
  });

  std::string out;
  std::string appended;
  out.reserve(ascii ? static_cast<size_t>(npoints * 60 + conn.size() * 8 + ncells * 16 + 1024) : 4096);
  absl::StrAppend(&out, "<?xml version=\"1.0\"?>\n",
                  "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" "
                  "header_type=\"UInt64\"",
                  compress ? " compressor=\"vtkZLibDataCompressor\"" : "", ">\n", "  <UnstructuredGrid>\n",
                  "    <Piece NumberOfPoints=\"", npoints, "\" NumberOfCells=\"", ncells, "\">\n");

  // Writes one DataArray. `text` formats the values as ASCII; `bytes` gives them little-endian.
  auto array = [&](absl::string_view indent, absl::string_view type, absl::string_view name, int ncomp, auto&& text,
                   auto&& bytes) -> absl::Status {
    absl::StrAppend(&out, indent, "<DataArray type=\"", type, "\" Name=\"", name, "\"");
    if (ncomp != 1) absl::StrAppend(&out, " NumberOfComponents=\"", ncomp, "\"");
    absl::StrAppend(&out, " format=\"", format, "\"");
    if (ascii) {
      out.append(">\n");
      text();
      absl::StrAppend(&out, indent, "</DataArray>\n");
      return absl::OkStatus();
    }
    ASSIGN_OR_RETURN(const Block block, MakeBlock(bytes(), compress));
    if (options.encoding == Encoding::kBase64) {
      // Header and data as two base64 chunks, as VTK writes them.
      absl::StrAppend(&out, ">\n", indent, "  ", absl::Base64Escape(block.header), absl::Base64Escape(block.data), "\n",
                      indent, "</DataArray>\n");
    } else {
      absl::StrAppend(&out, " offset=\"", appended.size(), "\"/>\n");
      appended.append(block.header);
      appended.append(block.data);
    }
    return absl::OkStatus();
  };
  auto int_lines = [&](const auto& v, size_t per_line) {
    for (size_t i = 0; i < v.size(); ++i) {
      vtk::AppendInt(&out, static_cast<int64_t>(v[i]));
      out.push_back((i + 1) % per_line == 0 || i + 1 == v.size() ? '\n' : ' ');
    }
  };

  out.append("      <Points>\n");
  RETURN_IF_ERROR(array(
      "        ", "Float64", "Points", 3,
      [&] {
        for (size_t i = 0; i < m.coords.size(); ++i) {
          vtk::AppendDouble(&out, m.coords[i]);
          out.push_back(i % 3 == 2 ? '\n' : ' ');
        }
      },
      [&] { return LittleEndianBytes(m.coords); }));
  out.append("      </Points>\n      <Cells>\n");
  RETURN_IF_ERROR(array(
      "        ", "Int64", "connectivity", 1,
      [&] {
        for (size_t c = 0; c < offsets.size(); ++c) {
          for (int64_t i = c == 0 ? 0 : offsets[c - 1]; i < offsets[c]; ++i) {
            vtk::AppendInt(&out, conn[i]);
            out.push_back(i + 1 == offsets[c] ? '\n' : ' ');
          }
        }
      },
      [&] { return LittleEndianBytes(conn); }));
  RETURN_IF_ERROR(array(
      "        ", "Int64", "offsets", 1, [&] { int_lines(offsets, 16); }, [&] { return LittleEndianBytes(offsets); }));
  RETURN_IF_ERROR(array(
      "        ", "UInt8", "types", 1, [&] { int_lines(types, 32); }, [&] { return LittleEndianBytes(types); }));
  out.append("      </Cells>\n      <CellData Scalars=\"block_id\">\n");
  RETURN_IF_ERROR(array(
      "        ", "Int32", "block_id", 1, [&] { int_lines(tags, 16); }, [&] { return LittleEndianBytes(tags); }));
  // Provenance: -1 on the lower-dimensional cells.
  if (file.input_cell.size() == static_cast<size_t>(m.ncells())) {
    std::vector<int32_t> input_cell(file.input_cell.begin(), file.input_cell.end());
    input_cell.resize(ncells, -1);
    RETURN_IF_ERROR(array(
        "        ", "Int32", "input_cell", 1, [&] { int_lines(input_cell, 16); },
        [&] { return LittleEndianBytes(input_cell); }));
  }
  // Named data arrays (MeshFile::cell_data / point_data) as Float64.
  auto doubles = [&](absl::string_view name, const std::vector<double>& values, int components) {
    return array(
        "        ", "Float64", name, components,
        [&] {
          for (size_t i = 0; i < values.size(); ++i) {
            vtk::AppendDouble(&out, values[i]);
            out.push_back((i + 1) % 8 == 0 || i + 1 == values.size() ? '\n' : ' ');
          }
        },
        [&] { return LittleEndianBytes(values); });
  };
  for (const auto& [name, values] : file.cell_data) {
    const int nc = file.Components(false, name);
    std::vector<double> all = values;
    all.resize(static_cast<size_t>(ncells) * nc, std::numeric_limits<double>::quiet_NaN());  // lower cells: NaN
    RETURN_IF_ERROR(doubles(name, all, nc));
  }
  out.append("      </CellData>\n");
  if (file.input_node.size() == static_cast<size_t>(npoints) || !file.point_data.empty()) {
    out.append("      <PointData>\n");
    if (file.input_node.size() == static_cast<size_t>(npoints)) {
      const std::vector<int32_t> input_node(file.input_node.begin(), file.input_node.end());
      RETURN_IF_ERROR(array(
          "        ", "Int32", "input_node", 1, [&] { int_lines(input_node, 16); },
          [&] { return LittleEndianBytes(input_node); }));
    }
    for (const auto& [name, values] : file.point_data) RETURN_IF_ERROR(doubles(name, values, file.Components(true, name)));
    out.append("      </PointData>\n");
  }
  out.append("    </Piece>\n  </UnstructuredGrid>\n");
  if (options.encoding == Encoding::kBinary) {
    out.append("  <AppendedData encoding=\"raw\">\n   _");
    out.append(appended);
    out.append("\n  </AppendedData>\n");
  }
  out.append("</VTKFile>\n");
  return out;
}

}  // namespace meshadapt::io
