#pragma once
// A small, strict, non-validating XML reader for the formats that are "XML" only in shape (.xit).
//
// Why not Boost.PropertyTree: a ternary cube table has 6561 `<s>` elements; we want each element's
// character data as a view into the input (no copy) so that the table reader can run
// std::from_chars over it, and we want byte offsets for error messages with line numbers.
//
// Supported: elements, attributes (syntax checked, values ignored), self-closing tags, comments,
// processing instructions, a DOCTYPE without internal subset, CDATA, the five predefined entities
// and numeric character references. Not supported (ParseError): unknown entities, mismatched or
// unclosed tags, text outside the root element.

#include <cstddef>
#include <cstdint>
#include <deque>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace snapmc::formats::detail::xml {

/// Malformed XML; `offset` is the byte position of the problem in the input.
class ParseError : public std::runtime_error {
 public:
  ParseError(std::size_t offset, const std::string& what) : std::runtime_error(what), offset_(offset) {}
  [[nodiscard]] std::size_t offset() const { return offset_; }

 private:
  std::size_t offset_;
};

struct Node {
  std::string_view name;
  std::size_t offset = 0;  ///< byte offset of the start tag's '<'
  int parent = -1;
  int first_child = -1;
  int last_child = -1;
  int next_sibling = -1;
  /// Character data directly inside the element, concatenated over comments and child elements
  /// (entities decoded). A view into the input when it came in one piece, else into the document.
  std::string_view text;
};

class Document {
 public:
  /// Parses `src`, which must outlive the document. Throws ParseError.
  explicit Document(std::string_view src) : src_(src) { parse(); }
  Document(const Document&) = delete;
  Document& operator=(const Document&) = delete;

  [[nodiscard]] int root() const { return root_; }
  [[nodiscard]] const Node& node(int i) const { return nodes_[static_cast<std::size_t>(i)]; }
  [[nodiscard]] std::size_t size() const { return nodes_.size(); }

  /// 1-based line of a byte offset.
  [[nodiscard]] int line_of(std::size_t offset) const {
    int line = 1;
    const std::size_t end = offset < src_.size() ? offset : src_.size();
    for (std::size_t i = 0; i < end; ++i)
      if (src_[i] == '\n') ++line;
    return line;
  }

 private:
  std::string_view src_;
  std::size_t pos_ = 0;
  std::vector<Node> nodes_;
  std::deque<std::string> owned_;  // deque: growing it never moves the strings views point into
  int root_ = -1;

  [[noreturn]] void fail(std::size_t at, const std::string& what) const { throw ParseError(at, what); }

  static bool is_space(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; }
  static bool is_name_start(char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || c == '_' || c == ':' ||
           static_cast<unsigned char>(c) >= 0x80;
  }
  static bool is_name_char(char c) {
    return is_name_start(c) || (c >= '0' && c <= '9') || c == '-' || c == '.';
  }
  static bool all_space(std::string_view s) {
    for (char c : s)
      if (!is_space(c)) return false;
    return true;
  }

  [[nodiscard]] bool starts_with(std::string_view s) const { return src_.substr(pos_, s.size()) == s; }

  void skip_space() {
    while (pos_ < src_.size() && is_space(src_[pos_])) ++pos_;
  }

  /// Skips up to and including `terminator`; fails naming `what` at `start` if it never comes.
  void skip_past(std::string_view terminator, std::size_t start, const char* what) {
    const std::size_t e = src_.find(terminator, pos_);
    if (e == std::string_view::npos) fail(start, std::string("unterminated ") + what);
    pos_ = e + terminator.size();
  }

  std::string_view read_name() {
    const std::size_t start = pos_;
    if (pos_ >= src_.size() || !is_name_start(src_[pos_])) {
      if (pos_ >= src_.size()) fail(pos_, "unexpected end of file in a tag");
      fail(pos_, std::string("invalid character '") + src_[pos_] + "' where a tag or attribute name was expected");
    }
    while (pos_ < src_.size() && is_name_char(src_[pos_])) ++pos_;
    return src_.substr(start, pos_ - start);
  }

  // Skips a comment, PI, DOCTYPE at pos_ (which is at '<'); returns false if none is there.
  bool skip_misc() {
    const std::size_t start = pos_;
    if (starts_with("<!--")) {
      pos_ += 4;
      skip_past("-->", start, "comment");
      return true;
    }
    if (starts_with("<?")) {
      pos_ += 2;
      skip_past("?>", start, "processing instruction");
      return true;
    }
    if (starts_with("<!DOCTYPE")) {
      int depth = 0;
      for (; pos_ < src_.size(); ++pos_) {
        const char c = src_[pos_];
        if (c == '[') ++depth;
        else if (c == ']') --depth;
        else if (c == '>' && depth <= 0) {
          ++pos_;
          return true;
        }
      }
      fail(start, "unterminated DOCTYPE");
    }
    return false;
  }

  static void append_utf8(std::string& out, std::uint32_t cp) {
    if (cp < 0x80) {
      out += static_cast<char>(cp);
    } else if (cp < 0x800) {
      out += static_cast<char>(0xC0 | (cp >> 6));
      out += static_cast<char>(0x80 | (cp & 0x3F));
    } else if (cp < 0x10000) {
      out += static_cast<char>(0xE0 | (cp >> 12));
      out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
      out += static_cast<char>(0x80 | (cp & 0x3F));
    } else {
      out += static_cast<char>(0xF0 | (cp >> 18));
      out += static_cast<char>(0x80 | ((cp >> 12) & 0x3F));
      out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
      out += static_cast<char>(0x80 | (cp & 0x3F));
    }
  }

  /// Decodes entities of the raw segment starting at byte `base`.
  std::string decode(std::string_view raw, std::size_t base) const {
    std::string out;
    out.reserve(raw.size());
    for (std::size_t i = 0; i < raw.size(); ++i) {
      if (raw[i] != '&') {
        out += raw[i];
        continue;
      }
      const std::size_t semi = raw.find(';', i);
      if (semi == std::string_view::npos || semi - i > 12) fail(base + i, "unterminated entity reference");
      const std::string_view ent = raw.substr(i + 1, semi - i - 1);
      if (ent == "lt") out += '<';
      else if (ent == "gt") out += '>';
      else if (ent == "amp") out += '&';
      else if (ent == "quot") out += '"';
      else if (ent == "apos") out += '\'';
      else if (ent.size() >= 2 && ent[0] == '#') {
        std::uint32_t cp = 0;
        const bool hex = ent[1] == 'x' || ent[1] == 'X';
        const std::string_view digits = ent.substr(hex ? 2 : 1);
        if (digits.empty()) fail(base + i, "empty character reference");
        for (char c : digits) {
          std::uint32_t d;
          if (c >= '0' && c <= '9') d = static_cast<std::uint32_t>(c - '0');
          else if (hex && c >= 'a' && c <= 'f') d = static_cast<std::uint32_t>(c - 'a' + 10);
          else if (hex && c >= 'A' && c <= 'F') d = static_cast<std::uint32_t>(c - 'A' + 10);
          else fail(base + i, "invalid character reference &" + std::string(ent) + ";");
          cp = cp * (hex ? 16u : 10u) + d;
          if (cp > 0x10FFFF) fail(base + i, "character reference out of range");
        }
        append_utf8(out, cp);
      } else {
        fail(base + i, "unknown entity &" + std::string(ent) + ";");
      }
      i = semi;
    }
    return out;
  }

  /// Appends a character-data segment to node `n`.
  void add_text(int n, std::string_view raw, std::size_t base, bool is_cdata) {
    if (raw.empty()) return;
    Node& node = nodes_[static_cast<std::size_t>(n)];
    const bool needs_decoding = !is_cdata && raw.find('&') != std::string_view::npos;
    if (!needs_decoding && node.text.empty()) {
      node.text = raw;
      return;
    }
    // Whitespace next to whitespace changes nothing any reader of ours looks at.
    if (!needs_decoding && all_space(raw) && all_space(node.text)) return;
    std::string joined(node.text);
    joined += needs_decoding ? decode(raw, base) : std::string(raw);
    owned_.push_back(std::move(joined));
    node.text = owned_.back();
  }

  void parse() {
    std::vector<int> open;  // stack of open element indices
    // At most one node per '<' (an upper bound; end tags and comments also count).
    std::size_t lts = 0;
    for (char c : src_) lts += c == '<';
    nodes_.reserve(lts / 2 + 1);
    if (src_.substr(0, 3) == "\xEF\xBB\xBF") pos_ = 3;  // UTF-8 byte order mark
    while (pos_ < src_.size()) {
      if (src_[pos_] != '<') {
        const std::size_t start = pos_;
        const std::size_t lt = src_.find('<', pos_);
        pos_ = lt == std::string_view::npos ? src_.size() : lt;
        const std::string_view raw = src_.substr(start, pos_ - start);
        if (open.empty()) {
          if (!all_space(raw))
            fail(start, root_ < 0 ? "text before the root element" : "text after the root element");
        } else {
          add_text(open.back(), raw, start, false);
        }
        continue;
      }
      if (skip_misc()) continue;
      const std::size_t start = pos_;
      if (starts_with("<![CDATA[")) {
        if (open.empty()) fail(start, "CDATA outside the root element");
        pos_ += 9;
        const std::size_t e = src_.find("]]>", pos_);
        if (e == std::string_view::npos) fail(start, "unterminated CDATA section");
        add_text(open.back(), src_.substr(pos_, e - pos_), pos_, true);
        pos_ = e + 3;
        continue;
      }
      if (starts_with("</")) {
        pos_ += 2;
        const std::string_view name = read_name();
        skip_space();
        if (pos_ >= src_.size() || src_[pos_] != '>') fail(start, "malformed end tag </" + std::string(name));
        ++pos_;
        if (open.empty()) fail(start, "end tag </" + std::string(name) + "> without a start tag");
        const Node& top = nodes_[static_cast<std::size_t>(open.back())];
        if (top.name != name)
          fail(start, "end tag </" + std::string(name) + "> does not match <" + std::string(top.name) + "> (line " +
                          std::to_string(line_of(top.offset)) + ")");
        open.pop_back();
        continue;
      }
      // Start tag.
      ++pos_;
      if (open.empty() && root_ >= 0) fail(start, "a second root element");
      const std::string_view name = read_name();
      Node node;
      node.name = name;
      node.offset = start;
      node.parent = open.empty() ? -1 : open.back();
      const int idx = static_cast<int>(nodes_.size());
      nodes_.push_back(node);
      if (node.parent >= 0) {
        Node& p = nodes_[static_cast<std::size_t>(node.parent)];
        if (p.last_child >= 0) nodes_[static_cast<std::size_t>(p.last_child)].next_sibling = idx;
        else p.first_child = idx;
        p.last_child = idx;
      } else {
        root_ = idx;
      }
      bool self_closing = false;
      for (;;) {
        skip_space();
        if (pos_ >= src_.size()) fail(start, "unexpected end of file in tag <" + std::string(name) + ">");
        if (src_[pos_] == '>') {
          ++pos_;
          break;
        }
        if (src_[pos_] == '/') {
          if (pos_ + 1 >= src_.size() || src_[pos_ + 1] != '>') fail(pos_, "stray '/' in tag <" + std::string(name) + ">");
          pos_ += 2;
          self_closing = true;
          break;
        }
        const std::size_t astart = pos_;
        const std::string_view aname = read_name();
        skip_space();
        if (pos_ >= src_.size() || src_[pos_] != '=')
          fail(astart, "attribute '" + std::string(aname) + "' of <" + std::string(name) + "> has no value");
        ++pos_;
        skip_space();
        if (pos_ >= src_.size() || (src_[pos_] != '"' && src_[pos_] != '\''))
          fail(astart, "attribute '" + std::string(aname) + "' value is not quoted");
        const char q = src_[pos_++];
        const std::size_t e = src_.find(q, pos_);
        if (e == std::string_view::npos) fail(astart, "unterminated attribute value");
        pos_ = e + 1;
      }
      if (!self_closing) open.push_back(idx);
    }
    if (!open.empty()) {
      const Node& top = nodes_[static_cast<std::size_t>(open.back())];
      fail(src_.size(), "unexpected end of file: <" + std::string(top.name) + "> (line " +
                            std::to_string(line_of(top.offset)) + ") is not closed");
    }
    if (root_ < 0) fail(src_.size(), "no root element (empty file?)");
  }
};

}  // namespace snapmc::formats::detail::xml
