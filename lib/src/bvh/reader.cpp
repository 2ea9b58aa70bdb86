#include "stylefill/bvh/reader.hpp"

#include "stylefill/base/fs.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <optional>
#include <vector>

namespace stylefill::bvh {

namespace {

struct Token {
  std::string_view text;
  int line = 0;
  int column = 0;
};

// Splits text into whitespace-separated tokens, with '{' and '}' always tokens of
// their own. Tracks 1-based line and column. Stops at the first NUL byte or other
// control character, which marks binary input.
//
// The bytes come from a text in memory or, for files, from a window the lexer refills
// as it goes: tokens and joint names are short (ReaderLimits), so memory does not grow
// with the file and a hostile file is refused as soon as its first bad token is read.
// A token's text is valid until the next call.
class Lexer {
 public:
  static constexpr std::size_t kWindowBytes = std::size_t{1} << 20;

  Lexer(std::string_view text, const std::string& source, const ReaderLimits& limits)
      : text_(text), size_(text.size()), source_(source), limits_(limits), eof_(true) {}
  Lexer(InputFile& file, const std::string& source, const ReaderLimits& limits)
      : size_(file.size()), source_(source), limits_(limits), file_(&file) {
    window_.reserve(kWindowBytes);
  }

  // Steps over a UTF-8 byte order mark at the very start. (Text in memory is all there
  // is: eof_ is set from the start, so an input shorter than the mark ends the loop.)
  Status skip_bom() {
    while (text_.size() < 3 && !eof_) SF_TRY(fill_keep(pos_));
    if (text_.size() >= 3 && static_cast<unsigned char>(text_[0]) == 0xEF &&
        static_cast<unsigned char>(text_[1]) == 0xBB && static_cast<unsigned char>(text_[2]) == 0xBF)
      pos_ = 3;
    return {};
  }

  // Next token, or an empty token at end of input.
  Result<Token> next() {
    SF_TRY(skip_space());
    Token t{{}, line_, col_};
    SF_ASSIGN(const bool any, have());
    if (!any) return t;
    const char c = text_[pos_];
    if (c == '{' || c == '}') {
      t.text = text_.substr(pos_, 1);
      advance(1);
      return t;
    }
    std::size_t start = pos_;
    for (;;) {
      if (pos_ >= text_.size()) {
        SF_TRY(fill_keep(start));
        if (pos_ >= text_.size()) break;
      }
      const unsigned char d = static_cast<unsigned char>(text_[pos_]);
      if (d == ' ' || d == '\t' || d == '\r' || d == '\n' || d == '\v' || d == '\f' || d == '{' ||
          d == '}')
        break;
      if (d < 0x20 || d == 0x7f)
        return make_error(ErrorCode::parse, "binary or control character (byte 0x" + hex(d) +
                                                ") in the file; this is not a BVH text file",
                          source_, line_, col_);
      ++pos_;
      ++col_;
      if (pos_ - start > limits_.max_token_bytes)
        return make_error(ErrorCode::parse,
                          "token longer than " + std::to_string(limits_.max_token_bytes) +
                              " bytes; this is not a BVH file",
                          source_, t.line, t.column);
    }
    t.text = text_.substr(start, pos_ - start);
    return t;
  }

  // The rest of the current line after the last token (trimmed), consumed, or
  // nullopt when it is longer than max_token_bytes (then it is not read further). Used
  // for joint names, which some exporters write with spaces.
  Result<std::optional<std::string_view>> rest_of_line() {
    std::size_t start = pos_;
    for (;;) {
      if (pos_ >= text_.size()) {
        SF_TRY(fill_keep(start));
        if (pos_ >= text_.size()) break;
      }
      if (text_[pos_] == '\n' || text_[pos_] == '{') break;
      if (pos_ - start >= limits_.max_token_bytes) return std::optional<std::string_view>();
      ++pos_;
      ++col_;
    }
    std::string_view s = text_.substr(start, pos_ - start);
    while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
    while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
    return std::optional<std::string_view>(s);
  }

  // Bytes after the current position, counted from the size when the input was opened.
  std::size_t remaining_bytes() const {
    const std::size_t at = base_ + pos_;
    return at < size_ ? size_ - at : 0;
  }
  int line() const { return line_; }
  int column() const { return col_; }

 private:
  static std::string hex(unsigned char d) {
    const char* digits = "0123456789abcdef";
    return {digits[d >> 4], digits[d & 15]};
  }
  void advance(std::size_t n) {
    pos_ += n;
    col_ += static_cast<int>(n);
  }
  // Is there a byte at pos_ (reading more of a file when needed)?
  Result<bool> have() {
    if (pos_ < text_.size()) return true;
    SF_TRY(fill_keep(pos_));
    return pos_ < text_.size();
  }
  // Reads more of the file into the window, keeping the bytes from `keep` on (the
  // token being scanned); `keep` and pos_ follow the bytes they point at. A no-op
  // for text in memory and at the end of the file.
  Status fill_keep(std::size_t& keep) {
    if (!file_ || eof_) return {};
    window_.erase(0, keep);
    base_ += keep;
    pos_ -= keep;
    keep = 0;
    const std::size_t kept = window_.size();
    window_.resize(std::max(kWindowBytes, kept + 4096));
    auto got = file_->read(window_.data() + kept, window_.size() - kept);
    if (!got.ok()) {
      window_.resize(kept);
      text_ = window_;
      return got.take_error();
    }
    window_.resize(kept + *got);
    if (*got == 0) eof_ = true;
    text_ = window_;
    return {};
  }
  Status skip_space() {
    for (;;) {
      SF_ASSIGN(const bool any, have());
      if (!any) return {};
      const char c = text_[pos_];
      if (c == '\n') {
        ++line_;
        col_ = 1;
        ++pos_;
      } else if (c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f') {
        advance(1);
      } else {
        return {};
      }
    }
  }

  std::string_view text_;  // the text, or the file's window
  std::size_t size_ = 0;   // bytes of the whole input
  const std::string& source_;
  const ReaderLimits& limits_;
  InputFile* file_ = nullptr;
  std::string window_;
  bool eof_ = false;
  std::size_t base_ = 0;  // input offset of text_[0]
  std::size_t pos_ = 0;
  int line_ = 1;
  int col_ = 1;
};

class Parser {
 public:
  template <class Input>
  Parser(Input& input, std::string source, const ReaderLimits& limits)
      : source_(std::move(source)), lex_(input, source_, limits), limits_(limits) {
    doc_.source = source_;
  }

  Result<BvhDocument> parse() {
    SF_TRY(lex_.skip_bom());
    SF_TRY(expect_word("HIERARCHY"));
    SF_TRY(parse_hierarchy());
    SF_TRY(parse_motion());
    SF_TRY(doc_.validate());
    return std::move(doc_);
  }

 private:
  Error error_at(const Token& t, const std::string& msg) const {
    return make_error(ErrorCode::parse, msg, source_, t.line, t.column);
  }
  std::string describe(const Token& t) const {
    if (t.text.empty()) return "end of file";
    std::string out;  // appended, not operator+: GCC 12 warns falsely (-Wrestrict) on that
    out.reserve(t.text.size() + 2);
    return out.append("'").append(t.text).append("'");
  }

  Result<Token> take() { return lex_.next(); }

  Status expect_word(std::string_view word) {
    SF_ASSIGN(Token t, take());
    if (t.text != word) return error_at(t, "expected '" + std::string(word) + "', found " + describe(t));
    return {};
  }

  Result<double> number(const Token& t, std::string_view what) {
    if (t.text.empty()) return error_at(t, "file ends where " + std::string(what) + " was expected");
    std::string_view s = t.text;
    if (s.size() > 1 && s.front() == '+') s.remove_prefix(1);
    double v = 0;
    auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
    if (ec == std::errc::result_out_of_range)
      return error_at(t, std::string(what) + " " + describe(t) + " is out of range");
    if (ec != std::errc() || ptr != s.data() + s.size())
      return error_at(t, "expected " + std::string(what) + ", found " + describe(t));
    if (!std::isfinite(v)) return error_at(t, std::string(what) + " must be finite, found " + describe(t));
    return v;
  }

  // A number that is motion data: an OFFSET or a channel value.
  Result<double> value(const Token& t, std::string_view what) {
    SF_ASSIGN(const double v, number(t, what));
    if (std::abs(v) > limits_.max_abs_value)
      return error_at(t, std::string(what) + " " + describe(t) + " is out of range (at most " +
                             shortest(limits_.max_abs_value) + " in magnitude)");
    return v;
  }

  static std::string shortest(double v) {
    char buf[32];
    const auto end = std::to_chars(buf, buf + sizeof buf, v).ptr;
    return std::string(buf, end);
  }

  Result<Vec3> offset_values() {
    Vec3 v{};
    for (int k = 0; k < 3; ++k) {
      SF_ASSIGN(Token t, take());
      SF_ASSIGN(v[k], value(t, "an OFFSET value"));
    }
    return v;
  }

  // HIERARCHY body: one ROOT block. Iterative with an explicit stack of open blocks.
  Status parse_hierarchy() {
    SF_ASSIGN(Token root_kw, take());
    if (root_kw.text != "ROOT") return error_at(root_kw, "expected 'ROOT', found " + describe(root_kw));
    SF_TRY(open_joint(root_kw, -1));

    struct Open {
      int joint;       // -1 for an End Site block
      int owner;       // joint owning the End Site
      int line;
      bool has_offset;
    };
    std::vector<Open> stack;
    stack.push_back({0, -1, root_kw.line, false});

    while (!stack.empty()) {
      SF_ASSIGN(Token t, take());
      Open& top = stack.back();
      if (t.text.empty())
        return error_at(t, "file ends inside the block opened at line " + std::to_string(top.line) +
                               " (unbalanced braces)");
      if (t.text == "OFFSET") {
        if (top.has_offset) return error_at(t, "second OFFSET in one block");
        SF_ASSIGN(Vec3 v, offset_values());
        if (top.joint >= 0)
          doc_.joints[top.joint].offset = v;
        else
          doc_.joints[top.owner].end_site = v;
        top.has_offset = true;
      } else if (t.text == "CHANNELS") {
        if (top.joint < 0) return error_at(t, "an End Site has no CHANNELS");
        BvhJoint& j = doc_.joints[top.joint];
        if (!j.channels.empty()) return error_at(t, "second CHANNELS line for joint '" + j.name + "'");
        SF_ASSIGN(Token n_tok, take());
        SF_ASSIGN(double n, number(n_tok, "a channel count"));
        if (n != std::floor(n) || n < 0 || n > 6)
          return error_at(n_tok, "channel count must be a whole number from 0 to 6, found " + describe(n_tok));
        for (int k = 0; k < static_cast<int>(n); ++k) {
          SF_ASSIGN(Token c, take());
          if (c.text.empty()) return error_at(c, "file ends in the CHANNELS list of joint '" + j.name + "'");
          auto ch = parse_channel(c.text);
          if (!ch)
            return error_at(c, "unknown channel " + describe(c) +
                                   " (expected Xposition, Yposition, Zposition, Xrotation, Yrotation or Zrotation)");
          j.channels.push_back(*ch);
        }
      } else if (t.text == "JOINT") {
        if (top.joint < 0) return error_at(t, "a JOINT cannot be inside an End Site");
        if (!top.has_offset) return error_at(t, "joint '" + doc_.joints[top.joint].name + "' needs an OFFSET before its children");
        if (static_cast<int>(stack.size()) >= limits_.max_depth)
          return error_at(t, "nesting deeper than " + std::to_string(limits_.max_depth) + " levels");
        const int parent = top.joint;
        SF_TRY(open_joint(t, parent));
        stack.push_back({static_cast<int>(doc_.joints.size()) - 1, -1, t.line, false});
      } else if (t.text == "End") {
        if (top.joint < 0) return error_at(t, "an End Site cannot be inside an End Site");
        SF_TRY(expect_word("Site"));
        SF_ASSIGN(Token brace, take());
        if (brace.text != "{") return error_at(brace, "expected '{' after End Site, found " + describe(brace));
        BvhJoint& j = doc_.joints[top.joint];
        if (j.end_site) return error_at(t, "joint '" + j.name + "' has two End Sites");
        const int owner = top.joint;
        stack.push_back({-1, owner, t.line, false});
      } else if (t.text == "}") {
        if (!top.has_offset) return error_at(t, "block opened at line " + std::to_string(top.line) + " has no OFFSET");
        stack.pop_back();
      } else if (t.text == "MOTION") {
        return error_at(t, "'MOTION' before the block opened at line " + std::to_string(top.line) +
                               " was closed (unbalanced braces)");
      } else if (t.text == "ROOT") {
        return error_at(t, "only one ROOT is supported");
      } else {
        return error_at(t, "unexpected " + describe(t) + " in HIERARCHY");
      }
    }
    return {};
  }

  // After ROOT/JOINT: the name (rest of line) and '{'.
  Status open_joint(const Token& kw, int parent) {
    if (static_cast<int>(doc_.joints.size()) >= limits_.max_joints)
      return error_at(kw, "more than " + std::to_string(limits_.max_joints) + " joints");
    SF_ASSIGN(const std::optional<std::string_view> rest, lex_.rest_of_line());
    if (!rest)
      return error_at(kw, "joint name longer than " + std::to_string(limits_.max_token_bytes) + " bytes");
    std::string name(*rest);
    if (name.empty()) return error_at(kw, "joint without a name");
    if (const std::string why = limits_.storable_joint_names ? joint_name_problem(name) : std::string();
        !why.empty()) {
      Token at = kw;  // the name starts after the keyword and one blank
      at.column = kw.column + static_cast<int>(kw.text.size()) + 1;
      return error_at(at, joint_name_message(name, why));
    }
    SF_ASSIGN(Token brace, take());
    if (brace.text != "{") return error_at(brace, "expected '{' after joint '" + name + "', found " + describe(brace));
    BvhJoint j;
    j.name = std::move(name);
    j.parent = parent;
    j.line = kw.line;
    doc_.joints.push_back(std::move(j));
    return {};
  }

  Status parse_motion() {
    SF_ASSIGN(Token m, take());
    if (m.text != "MOTION")
      return error_at(m, "expected 'MOTION' after the hierarchy, found " + describe(m));
    SF_ASSIGN(Token f, take());
    if (f.text != "Frames:") return error_at(f, "expected 'Frames:', found " + describe(f));
    SF_ASSIGN(Token n_tok, take());
    SF_ASSIGN(double n, number(n_tok, "a frame count"));
    if (n != std::floor(n) || n < 1)
      return error_at(n_tok, "Frames: must be a whole number of at least 1, found " + describe(n_tok));
    const std::string n_text(n_tok.text);  // the token's text does not outlive the next take()
    SF_TRY(expect_word("Frame"));
    SF_TRY(expect_word("Time:"));
    SF_ASSIGN(Token ft_tok, take());
    SF_ASSIGN(double ft, number(ft_tok, "a frame time"));
    if (!(ft > 0)) return error_at(ft_tok, "Frame Time: must be positive, found " + describe(ft_tok));
    if (ft < limits_.min_frame_time)
      return error_at(ft_tok, "Frame Time: " + describe(ft_tok) + " is below " + shortest(limits_.min_frame_time) +
                                  " seconds (more than " + shortest(1.0 / limits_.min_frame_time) +
                                  " frames per second)");
    doc_.frame_time = ft;

    const int channels = doc_.channel_count();
    if (channels == 0) return error_at(m, "the hierarchy has no channels, so there is nothing to animate");
    if (n * channels > static_cast<double>(limits_.max_values))
      return error_at(n_tok, "Frames: " + n_text + " with " + std::to_string(channels) +
                                 " channels is more than the limit of " + std::to_string(limits_.max_values) +
                                 " values in one clip");
    // Every value needs at least two bytes (a digit and a separator): refuse counts
    // the remaining text cannot hold before allocating anything.
    const double capacity = static_cast<double>(lex_.remaining_bytes() + 1) / 2.0;
    if (n * channels > capacity)
      return error_at(n_tok, "Frames: " + n_text + " is larger than the data: " +
                                 std::to_string(channels) +
                                 " values per frame need more than the rest of the file can hold");
    doc_.frame_count = static_cast<int>(n);
    doc_.frames.reserve(static_cast<std::size_t>(n) * channels);

    int prev_line = ft_tok.line;
    for (int frame = 0; frame < doc_.frame_count; ++frame) {
      int frame_line = 0;
      for (int c = 0; c < channels; ++c) {
        SF_ASSIGN(Token t, take());
        if (t.text.empty()) {
          if (c > 0)
            return make_error(ErrorCode::parse,
                              "frame " + std::to_string(frame + 1) + " has " + std::to_string(c) +
                                  " values, expected " + std::to_string(channels) + ", and the file ends there",
                              source_, frame_line, 1);
          return error_at(t, "file ends after frame " + std::to_string(frame) + " of " +
                                 std::to_string(doc_.frame_count) + " (Frames: is larger than the data)");
        }
        if (c == 0) {
          if (t.line == prev_line)
            return error_at(t, "frame " + std::to_string(frame) + " has more than " +
                                   std::to_string(channels) + " values");
          frame_line = t.line;
        } else if (t.line != frame_line) {
          return error_at(t, "frame " + std::to_string(frame + 1) + " (line " + std::to_string(frame_line) +
                                 ") has " + std::to_string(c) + " values, expected " + std::to_string(channels));
        }
        SF_ASSIGN(double v, value(t, "a channel value"));
        doc_.frames.push_back(v);
      }
      prev_line = frame_line;
    }
    SF_ASSIGN(Token extra, take());
    if (!extra.text.empty()) {
      if (extra.line == prev_line)
        return error_at(extra, "frame " + std::to_string(doc_.frame_count) + " has more than " +
                                   std::to_string(channels) + " values");
      return error_at(extra, "data after the last frame (Frames: says " + std::to_string(doc_.frame_count) + ")");
    }
    return {};
  }

  std::string source_;
  Lexer lex_;
  const ReaderLimits& limits_;
  BvhDocument doc_;
};

Error too_large(const ReaderLimits& limits, const std::string& source) {
  return make_error(ErrorCode::validation,
                    "file is larger than the " + std::to_string(limits.max_file_bytes) + "-byte limit", source);
}

}  // namespace

Result<BvhDocument> read_bvh(std::string_view text, std::string source, const ReaderLimits& limits) {
  if (text.size() > limits.max_file_bytes) return too_large(limits, source);
  if (text.empty()) return make_error(ErrorCode::parse, "file is empty", source, 1, 1);
  Parser p(text, std::move(source), limits);
  return p.parse();
}

Result<BvhDocument> read_bvh_file(const std::string& path, const ReaderLimits& limits) {
  SF_ASSIGN(InputFile file, InputFile::open(path));
  if (file.size() > limits.max_file_bytes) return too_large(limits, path);
  if (file.size() == 0) return make_error(ErrorCode::parse, "file is empty", path, 1, 1);
  Parser p(file, path, limits);
  return p.parse();
}

}  // namespace stylefill::bvh
